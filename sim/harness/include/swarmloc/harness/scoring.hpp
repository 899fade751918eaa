// How a run of the base station is scored against the truth: the simulator and `swarmloc
// replay` score with these, so a replay of a simulator's log reports what the run did.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "swarmloc/estimation/problem.hpp"
#include "swarmloc/geometry/pose2.hpp"
#include "swarmloc/sim/report.hpp"

namespace swarmloc::harness {

// One estimate record per unit of `unknown` (in that order) the solution resolves, against its
// true pose in `truth` at t (seconds since the world started): group "t0005" (a swarm's
// scoring instant) or the unit's id (a static network), range_mm the distance to the nearest
// other unit, headings when the unit has a full pose.
[[nodiscard]] std::vector<sim::EstimateRecord> score_solution(
    const estimation::Problem& problem, const estimation::Solution& solution,
    const std::map<std::string, geometry::Pose2>& truth, const std::vector<std::string>& unknown,
    const std::string& trial, bool swarm, double t, const std::string& estimator);

// The moving swarm's score over all its scoring instants. The RMSE alone rewards an estimator
// that reports few units: how many of the unknown units had an estimate at the scoring times,
// the median error, and the share within 1 % of the range to the nearest unit (the thesis's
// accuracy band, §5.1).
struct SwarmScore {
  std::optional<double> position_rmse_mm;  // none without estimates
  std::size_t estimates = 0;
  double estimated_fraction = 0;
  std::optional<double> median_error_mm, within_1pct_fraction;  // none without estimates
};
[[nodiscard]] SwarmScore swarm_score(const std::vector<sim::EstimateRecord>& estimates,
                                     std::size_t unknown_units);

// Every estimate of a run against its truth, for `swarmloc compare`: the swarm score, the 95th
// percentile and the share of gross errors, and the position NEES (eᵀ Σ⁻¹ e over x, y; 2 dof)
// per degree of freedom with its 95 % χ² band (the band of a mean of independent samples:
// a unit's estimates at consecutive instants are correlated, so a mean outside the band is a
// clear miscalibration, one inside it is necessary, not sufficient).
struct ErrorStats {
  SwarmScore score;
  std::optional<double> p95_error_mm;
  double gross_fraction = 0;  // share of estimates more than kGrossErrorMm off
  std::optional<double> nees_per_dof, nees_low, nees_high;
  std::size_t nees_samples = 0;  // estimates with an invertible covariance
};
inline constexpr double kGrossErrorMm = 300.0;
[[nodiscard]] ErrorStats error_stats(const std::vector<sim::EstimateRecord>& estimates,
                                     std::size_t unknown_units);

// The error keys of `s` as JSON (docs/cli.md, compare): estimates, estimated_fraction,
// gross_error_fraction, position_rmse_mm, median_error_mm, p95_error_mm, within_1pct_fraction;
// null where there were no estimates. Not the NEES.
[[nodiscard]] nlohmann::json error_stats_json(const ErrorStats& s);

}  // namespace swarmloc::harness
