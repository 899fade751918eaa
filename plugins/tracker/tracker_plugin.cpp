// C-ABI face of the `tracker` estimator (estimator_abi.h). Stateful: each solve() fuses the
// measurements newer than those of earlier calls. No exception leaves the library.
#include <new>
#include <string>

#include "swarmloc/estimator/estimator_abi.h"
#include "tracker.hpp"

struct swl_estimator {
  explicit swl_estimator(const swarmloc::tracker::Options& o) : tracker(o) {}
  swarmloc::tracker::Tracker tracker;
  std::string last_error;
};

namespace {

thread_local std::string g_create_error;

swl_estimator* tracker_create(const char* params_json) {
  try {
    swarmloc::tracker::Options options;
    std::string error;
    if (!swarmloc::tracker::parse_options(params_json, options, error)) {
      g_create_error = "tracker: " + error;
      return nullptr;
    }
    g_create_error.clear();
    return new swl_estimator(options);
  } catch (const std::exception& e) {
    g_create_error = std::string("tracker: ") + e.what();
    return nullptr;
  }
}

int32_t tracker_solve(swl_estimator* estimator, const swl_problem* problem, swl_solution* out) {
  if (estimator == nullptr) return 1;
  try {
    if (problem == nullptr || out == nullptr) {
      estimator->last_error = "tracker: problem or solution is NULL";
      return 1;
    }
    std::string error;
    if (!estimator->tracker.solve(*problem, *out, error)) {
      estimator->last_error = "tracker: " + error;
      return 1;
    }
    estimator->last_error.clear();
    return 0;
  } catch (const std::exception& e) {
    estimator->last_error = std::string("tracker: ") + e.what();
    return 1;
  }
}

const char* tracker_last_error(const swl_estimator* estimator) {
  return estimator == nullptr ? g_create_error.c_str() : estimator->last_error.c_str();
}

void tracker_destroy(swl_estimator* estimator) { delete estimator; }

const swl_estimator_api kApi = {
    SWARMLOC_ESTIMATOR_ABI_VERSION,
    sizeof(swl_estimator_api),
    "tracker",
    "Moving units and landmarks: one EKF over the stacked constant-velocity states of every "
    "tracked node, fed by timestamped range/bearing measurements, with Mahalanobis gating",
    tracker_create,
    tracker_solve,
    tracker_last_error,
    tracker_destroy,
};

}  // namespace

extern "C" __attribute__((visibility("default"))) const swl_estimator_api* swarmloc_estimator_api(
    void) {
  return &kApi;
}
