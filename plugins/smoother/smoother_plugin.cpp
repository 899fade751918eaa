// C-ABI face of the `smoother` estimator (estimator_abi.h, through plugins/common/abi_shim.hpp).
// Stateful: each solve() takes in the readings it has not seen, re-solves the window and
// marginalizes what left it. No exception leaves the library.
#include <memory>
#include <string>

#include "abi_shim.hpp"
#include "smoother.hpp"

struct swl_estimator {
  explicit swl_estimator(const swarmloc::smoother::Options& o) : smoother(o) {}
  swarmloc::smoother::Smoother smoother;
  std::string last_error;
};

namespace {

struct SmootherImpl {
  static constexpr const char* error_prefix = "smoother: ";

  static std::unique_ptr<swl_estimator> create(const char* params_json, std::string& error) {
    swarmloc::smoother::Options options;
    if (!swarmloc::smoother::parse_options(params_json, options, error)) return nullptr;
    return std::make_unique<swl_estimator>(options);
  }

  static bool solve(swl_estimator& e, const swl_problem& problem, swl_solution& out,
                    std::string& error) {
    return e.smoother.solve(problem, out, error);
  }

  static bool smoothed(swl_estimator& e, double t, const swl_problem& problem, swl_solution& out,
                       std::string& error) {
    return e.smoother.smoothed(problem, t, out, error);
  }
};

}  // namespace

SWARMLOC_ESTIMATOR_PLUGIN(SmootherImpl, "smoother",
                          "Moving swarm: fixed-lag smoother over every unit's states in a "
                          "sliding window, re-linearized each solve, robust range/bearing and "
                          "differential-drive motion factors, Schur-complement marginalization")
