// C-ABI face of the `joint` estimator (estimator_abi.h, through plugins/common/abi_shim.hpp).
// Everything behind it is C++; nothing C++ crosses the boundary and no exception leaves it.
#include <memory>
#include <string>

#include "abi_shim.hpp"
#include "joint_solver.hpp"

struct swl_estimator {
  swarmloc::joint::Options options;
  std::string last_error;
};

namespace {

struct JointImpl {
  static constexpr const char* error_prefix = "joint: ";

  static std::unique_ptr<swl_estimator> create(const char* params_json, std::string& error) {
    auto estimator = std::make_unique<swl_estimator>();
    if (!swarmloc::joint::parse_options(params_json, estimator->options, error)) return nullptr;
    return estimator;
  }

  static bool solve(swl_estimator& e, const swl_problem& problem, swl_solution& out,
                    std::string& error) {
    return swarmloc::joint::solve(problem, e.options, out, error);
  }
};

}  // namespace

SWARMLOC_ESTIMATOR_PLUGIN(JointImpl, "joint",
                          "Joint MAP over all unknown poses and landmarks: sparse "
                          "Levenberg-Marquardt on wrapped range/bearing residuals, optional "
                          "Huber/Cauchy loss, marginal covariances from the information matrix")
