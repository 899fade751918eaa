// The `gaussian` estimator: thesis Chapter 4 exactly (eq. 4.18/4.35, 4.41, 4.47, 4.48, 4.52,
// 4.54, 4.56, repeated measurements by eq. 3.5/3.6), run across the network in the order of
// Fig. 3.1 (swarmloc/estimation/network.hpp). Params (a JSON object, all optional):
//   refine_within_wave (bool, default true): units of one wave may use the units visited
//                                             before them in the same wave ("S3 improved with S2").
// No exception leaves this file: every entry point catches and reports through last_error.
#include <fmt/format.h>

#include <exception>
#include <new>
#include <nlohmann/json.hpp>
#include <string>

#include "swarmloc/estimation/network.hpp"
#include "swarmloc/estimator/abi_convert.hpp"
#include "swarmloc/estimator/estimator_abi.h"

struct swl_estimator {
  swarmloc::estimation::NetworkOptions options;
  std::string error;
};

namespace {

thread_local std::string g_create_error;

swl_estimator* create(const char* params_json) noexcept {
  try {
    g_create_error.clear();
    auto* e = new swl_estimator();
    const std::string text = params_json && *params_json ? params_json : "{}";
    nlohmann::json params;
    try {
      params = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& ex) {
      delete e;
      g_create_error = fmt::format("params: not valid JSON ({})", ex.what());
      return nullptr;
    }
    if (!params.is_object()) {
      delete e;
      g_create_error = fmt::format("params: must be a JSON object, got {}", params.type_name());
      return nullptr;
    }
    for (const auto& [key, value] : params.items()) {
      if (key == "refine_within_wave") {
        if (!value.is_boolean()) {
          delete e;
          g_create_error = "params.refine_within_wave: must be true or false";
          return nullptr;
        }
        e->options.refine_within_wave = value.get<bool>();
      } else {
        delete e;
        g_create_error = fmt::format("params.{}: unknown parameter (known: refine_within_wave)", key);
        return nullptr;
      }
    }
    return e;
  } catch (const std::exception& ex) {
    g_create_error = ex.what();
  } catch (...) {
    g_create_error = "unknown exception";
  }
  return nullptr;
}

int32_t solve(swl_estimator* e, const swl_problem* problem, swl_solution* out) noexcept {
  if (!e) return 1;
  try {
    e->error.clear();
    if (!problem || !out || (problem->unit_count > 0 && !out->units) ||
        (problem->landmark_count > 0 && !out->landmarks)) {
      e->error = "solve: NULL problem or output arrays";
      return 1;
    }
    auto p = swarmloc::estimator::problem_from_abi(*problem);
    if (!p) {
      e->error = p.error().message;
      return 1;
    }
    const auto solution = swarmloc::estimation::solve_network(*p, e->options);
    swarmloc::estimator::solution_to_abi(solution, *problem, *out);
    return 0;
  } catch (const std::exception& ex) {
    e->error = ex.what();
  } catch (...) {
    e->error = "unknown exception";
  }
  return 1;
}

const char* last_error(const swl_estimator* e) noexcept {
  return e ? e->error.c_str() : g_create_error.c_str();
}

void destroy(swl_estimator* e) noexcept { delete e; }

const swl_estimator_api kApi = {
    SWARMLOC_ESTIMATOR_ABI_VERSION,
    sizeof(swl_estimator_api),
    "gaussian",
    "Thesis Chapter 4: sequential inter-calibration and inverse-covariance fusion (Yang 2020)",
    create,
    solve,
    last_error,
    destroy,
};

}  // namespace

extern "C" __attribute__((visibility("default"))) const swl_estimator_api* swarmloc_estimator_api(void) {
  return &kApi;
}
