// The `gaussian` estimator: thesis Chapter 4 exactly (eq. 4.18/4.35, 4.41, 4.47, 4.48, 4.52,
// 4.54, 4.56, repeated measurements by eq. 3.5/3.6), run across the network in the order of
// Fig. 3.1 (swarmloc/estimation/network.hpp). Params (a JSON object, all optional):
//   refine_within_wave (bool, default true): units of one wave may use the units visited
//                                             before them in the same wave ("S3 improved with S2").
// No exception leaves this file: plugins/common/abi_shim.hpp catches at every entry point.
#include <fmt/format.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "abi_shim.hpp"
#include "swarmloc/estimation/network.hpp"
#include "swarmloc/plugin_host/abi_convert.hpp"

struct swl_estimator {
  swarmloc::estimation::NetworkOptions options;
  std::string last_error;
};

namespace {

struct GaussianImpl {
  static constexpr const char* error_prefix = "";

  static std::unique_ptr<swl_estimator> create(const char* params_json, std::string& error) {
    auto e = std::make_unique<swl_estimator>();
    const std::string text = params_json && *params_json ? params_json : "{}";
    nlohmann::json params;
    try {
      params = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& ex) {
      error = fmt::format("params: not valid JSON ({})", ex.what());
      return nullptr;
    }
    if (!params.is_object()) {
      error = fmt::format("params: must be a JSON object, got {}", params.type_name());
      return nullptr;
    }
    for (const auto& [key, value] : params.items()) {
      if (key != "refine_within_wave") {
        error = fmt::format("params.{}: unknown parameter (known: refine_within_wave)", key);
        return nullptr;
      }
      if (!value.is_boolean()) {
        error = "params.refine_within_wave: must be true or false";
        return nullptr;
      }
      e->options.refine_within_wave = value.get<bool>();
    }
    return e;
  }

  static bool solve(swl_estimator& e, const swl_problem& problem, swl_solution& out,
                    std::string& error) {
    auto p = swarmloc::plugin_host::problem_from_abi(problem);
    if (!p) {
      error = p.error().message;
      return false;
    }
    const auto solution = swarmloc::estimation::solve_network(*p, e.options);
    swarmloc::plugin_host::solution_to_abi(solution, problem, out);
    return true;
  }
};

}  // namespace

SWARMLOC_ESTIMATOR_PLUGIN(GaussianImpl, "gaussian",
                          "Thesis Chapter 4: sequential inter-calibration and inverse-covariance "
                          "fusion (Yang 2020)")
