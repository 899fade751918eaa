// C-ABI face of the `tracker` estimator (estimator_abi.h, through plugins/common/abi_shim.hpp).
// Stateful: each solve() fuses the measurements newer than those of earlier calls. No
// exception leaves the library.
#include <memory>
#include <string>

#include "abi_shim.hpp"
#include "tracker.hpp"

struct swl_estimator {
  explicit swl_estimator(const swarmloc::tracker::Options& o) : tracker(o) {}
  swarmloc::tracker::Tracker tracker;
  std::string last_error;
};

namespace {

struct TrackerImpl {
  static constexpr const char* error_prefix = "tracker: ";

  static std::unique_ptr<swl_estimator> create(const char* params_json, std::string& error) {
    swarmloc::tracker::Options options;
    if (!swarmloc::tracker::parse_options(params_json, options, error)) return nullptr;
    return std::make_unique<swl_estimator>(options);
  }

  static bool solve(swl_estimator& e, const swl_problem& problem, swl_solution& out,
                    std::string& error) {
    return e.tracker.solve(problem, out, error);
  }
};

}  // namespace

SWARMLOC_ESTIMATOR_PLUGIN(TrackerImpl, "tracker",
                          "Moving units and landmarks: one EKF over the stacked constant-velocity "
                          "states of every tracked node, fed by timestamped range/bearing "
                          "measurements, with Mahalanobis gating")
