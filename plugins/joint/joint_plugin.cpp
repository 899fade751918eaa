// C-ABI face of the `joint` estimator (estimator_abi.h). Everything behind it is C++; nothing
// C++ crosses the boundary and no exception leaves it.
#include <new>
#include <string>

#include "joint_solver.hpp"
#include "swarmloc/estimator/estimator_abi.h"

struct swl_estimator {
  swarmloc::joint::Options options;
  std::string last_error;
};

namespace {

thread_local std::string g_create_error;

swl_estimator* joint_create(const char* params_json) {
  try {
    auto* estimator = new swl_estimator;
    std::string error;
    if (!swarmloc::joint::parse_options(params_json, estimator->options, error)) {
      g_create_error = "joint: " + error;
      delete estimator;
      return nullptr;
    }
    g_create_error.clear();
    return estimator;
  } catch (const std::exception& e) {
    g_create_error = std::string("joint: ") + e.what();
    return nullptr;
  }
}

int32_t joint_solve(swl_estimator* estimator, const swl_problem* problem, swl_solution* out) {
  if (estimator == nullptr) return 1;
  try {
    if (problem == nullptr || out == nullptr) {
      estimator->last_error = "joint: problem or solution is NULL";
      return 1;
    }
    std::string error;
    if (!swarmloc::joint::solve(*problem, estimator->options, *out, error)) {
      estimator->last_error = "joint: " + error;
      return 1;
    }
    estimator->last_error.clear();
    return 0;
  } catch (const std::exception& e) {
    estimator->last_error = std::string("joint: ") + e.what();
    return 1;
  }
}

const char* joint_last_error(const swl_estimator* estimator) {
  return estimator == nullptr ? g_create_error.c_str() : estimator->last_error.c_str();
}

void joint_destroy(swl_estimator* estimator) { delete estimator; }

const swl_estimator_api kApi = {
    SWARMLOC_ESTIMATOR_ABI_VERSION,
    sizeof(swl_estimator_api),
    "joint",
    "Joint MAP over all unknown poses and landmarks: sparse Levenberg-Marquardt on wrapped "
    "range/bearing residuals, optional Huber/Cauchy loss, marginal covariances from the "
    "information matrix",
    joint_create,
    joint_solve,
    joint_last_error,
    joint_destroy,
};

}  // namespace

extern "C" __attribute__((visibility("default"))) const swl_estimator_api* swarmloc_estimator_api(
    void) {
  return &kApi;
}
