// How close an estimator comes to the physical limit: the Cramér–Rao bound of a
// problem from the Fisher information of all its measurements at the true poses, and a
// Monte-Carlo that re-draws every measurement (and every known unit's prior) with fresh noise,
// runs an estimator and compares its RMSE with √CRLB and its claimed covariance with its actual
// error (NEES).
//
// Model (the one every estimator here assumes): a measurement from unit i to
// node j is ρ = ‖pⱼ − pᵢ‖ + N(0, σρ²), θ = wrap(atan2(pⱼ − pᵢ) − φᵢ + N(0, σθ²)); a known unit
// with covariance Σ reports its pose as truth + N(0, Σ); one with a zero covariance is exact.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "swarmloc/estimation/problem.hpp"
#include "swarmloc/geometry/pose2.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::accuracy {

// True poses, index-aligned with a Problem's units and landmarks.
struct Truth {
  std::vector<geometry::Pose2> units;
  std::vector<Eigen::Vector2d> landmarks;
};

// truth.json: {"units": [{"id": "S2", "pose": {"x": mm, "y": mm, "phi": rad}}, ...],
//              "landmarks": [{"id": "L1", "position": {"x": mm, "y": mm}}, ...]}
// Entries are matched to the problem by id. Every unknown unit and every landmark needs one; a
// known unit without one is taken to be exactly where the problem says. Errors name the field.
[[nodiscard]] hal::Result<Truth> truth_from_json(const nlohmann::json& j,
                                                 const estimation::Problem& problem);
[[nodiscard]] hal::Result<Truth> parse_truth(std::string_view text,
                                             const estimation::Problem& problem);
[[nodiscard]] nlohmann::json truth_to_json(const Truth& truth, const estimation::Problem& problem);

// The bound per node. What is observable follows the same chain as the estimators (a node seen
// from a full pose gets a position; a positioned unit that sees a positioned node gets a
// heading; a unit that sees two positioned nodes gets both). Exact known units are not states.
struct NodeBound {
  estimation::Resolution resolution = estimation::Resolution::unresolved;
  bool is_state = false;  // false for exact known units and unresolved nodes
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  // 2x2 top-left for positions
};

struct Bound {
  std::vector<NodeBound> units;
  std::vector<NodeBound> landmarks;
  Eigen::MatrixXd fisher;  // over the state, for tests and diagnostics
};

// CRLB = F⁻¹, F = Σₘ Jₘᵀ Rₘ⁻¹ Jₘ + Σ_priors Σ⁻¹ at the truth (Chang & Sahai 2006). Fails when a
// resolved node is still not determined (degenerate geometry), naming it.
[[nodiscard]] hal::Result<Bound> cramer_rao_bound(const estimation::Problem& problem,
                                                  const Truth& truth);

// Thesis §5.1.2 range outliers, injected in a fraction of the measurements: the beam misses the
// landmark and hits something behind it (range too long by U(min, max)), or a weak return reads
// 1 cm (the sensor model then gives 10 mm + landmark radius).
struct OutlierModel {
  double fraction = 0.0;
  double missed_min_mm = 500.0;
  double missed_max_mm = 3000.0;
  double weak_return_rho_mm = 63.0;  // 10 mm reading + R = 53 mm
};

// A fresh draw of every measurement and every known unit's reported pose around the truth.
[[nodiscard]] estimation::Problem sample_problem(const estimation::Problem& topology,
                                                 const Truth& truth, std::mt19937_64& rng,
                                                 const OutlierModel& outliers = {});

using SolveFn =
    std::function<hal::Result<estimation::Solution>(const estimation::Problem& problem)>;

struct MonteCarloOptions {
  int trials = 500;
  std::uint64_t seed = 1;
  OutlierModel outliers;
};

struct NodeStats {
  std::string id;
  bool is_landmark = false;
  estimation::Resolution resolution = estimation::Resolution::unresolved;  // of the bound
  int trials_resolved = 0;  // trials where the estimator resolved it as far as the bound
  double rmse_position_mm = 0.0;
  double crlb_position_mm = 0.0;  // √trace of the 2x2 bound
  double ratio_position = 0.0;    // RMSE / √CRLB (1 is the limit)
  double rmse_phi_rad = 0.0;      // full poses only
  double crlb_phi_rad = 0.0;
  double ratio_phi = 0.0;
  double claimed_position_mm = 0.0;  // √trace of the estimator's own covariance (mean)
  int nees_dof = 0;                  // 3 for full poses, 2 for positions
  double nees_mean = 0.0;            // ideal: nees_dof
  double nees_low = 0.0;             // 95 % band of the mean over the trials
  double nees_high = 0.0;
  int nees_invalid = 0;  // trials whose claimed covariance was not positive definite
};

struct Report {
  int trials = 0;
  int failed_trials = 0;
  std::string first_failure;
  std::vector<NodeStats> nodes;   // bounded units (in problem order), then bounded landmarks
  double rmse_position_mm = 0.0;  // over every bounded node: √(Σ MSE / count)
  double crlb_position_mm = 0.0;  // √(Σ trace / count)
  double ratio_position = 0.0;
  double nees_per_dof = 0.0;      // Σ NEES / Σ dof over all nodes and trials (ideal 1)
  double nees_per_dof_low = 0.0;  // 95 % χ² band for that pooled mean, nodes taken independent
  double nees_per_dof_high = 0.0;
  // Errors of nodes in one network are correlated, which widens the spread of the pooled mean
  // beyond the χ² band above; this 95 % interval comes from the trial-to-trial spread of the
  // per-trial NEES/dof instead (trials are independent), so it holds either way.
  double nees_per_dof_ci_low = 0.0;
  double nees_per_dof_ci_high = 0.0;
  int nodes_nees_in_band = 0;
};

// Runs `trials` fresh-noise solves. A trial whose solve fails is counted and skipped; if every
// trial fails the first failure is returned as the error.
[[nodiscard]] hal::Result<Report> run_monte_carlo(const estimation::Problem& topology,
                                                  const Truth& truth, const SolveFn& solve,
                                                  const MonteCarloOptions& options);

[[nodiscard]] nlohmann::json report_to_json(const Report& report);

// Quantile of the χ² distribution with `dof` degrees of freedom (dof may be large and
// non-integer), by bisection on the regularized lower incomplete gamma function.
[[nodiscard]] double chi2_quantile(double probability, double dof);

}  // namespace swarmloc::accuracy
