// Sensor pose calibration (thesis §3.4.3, eq. 3.7–3.11): the pose s = (u, v, φ) of a unit from
// its range-bearing measurements to a landmark placed at known positions, by iterative
// weighted least squares from an initial guess:
//   s' = s + (AᵀΣ⁻¹A)⁻¹ AᵀΣ⁻¹ (r − r_g),   Σ = diag(σρ₁², σθ₁², …)
// with the θ residuals wrapped. Unlike the thesis' fixed ten loops it stops on a convergence
// test, and a step that raises the cost Q = eᵀΣ⁻¹e is halved (so a rough guess still
// converges). The result carries the covariance (AᵀΣ⁻¹A)⁻¹ and the residuals.
#pragma once

#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "swarmloc/estimation/thesis.hpp"
#include "swarmloc/geometry/gaussian.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::estimation {

struct CalibrationPoint {
  Eigen::Vector2d landmark_mm = Eigen::Vector2d::Zero();  // known landmark position x_i
  Observation z;                                          // measured ρ_i, θ_i and σ's
};

struct CalibrationOptions {
  int max_iterations = 100;
  double position_tolerance_mm = 1e-6;  // converged when |δu|, |δv| are below this ...
  double angle_tolerance_rad = 1e-9;    // ... and |δφ| below this
  // AᵀΣ⁻¹A with a condition number above this (after scaling to unit diagonal) is a
  // degenerate layout.
  double max_condition = 1e12;
};

struct CalibrationResidual {
  double rho_mm = 0.0;     // measured − predicted
  double theta_rad = 0.0;  // wrapped
};

struct CalibrationResult {
  geometry::PoseGaussian pose;  // mean and (AᵀΣ⁻¹A)⁻¹
  int iterations = 0;
  double cost = 0.0;  // Q = eᵀΣ⁻¹e at the solution (χ² with 2N − 3 degrees of freedom)
  std::vector<CalibrationResidual> residuals;
};

// Errors (invalid_argument): fewer than 2 points, a non-finite value or σ ≤ 0 (naming the
// point), a landmark at the sensor position, a degenerate (singular) layout; (timeout): no
// convergence within max_iterations.
[[nodiscard]] hal::Result<CalibrationResult> calibrate_sensor_pose(
    std::span<const CalibrationPoint> points, const geometry::Pose2& initial_guess,
    const CalibrationOptions& options = {});

// The χ² test of a calibration: if the readings are Gaussian with the σ they claim (the model
// of §3.4.3), Q is χ² with 2N − 3 degrees of freedom. A p-value below the significance says
// the data contradict the model, and then the likely cause is searched for by refitting with
// the usual unit mistakes undone (θ in degrees, ρ in metres or centimetres); failing that, the
// point that dominates Q or the factor by which the σ's are too small is named.
struct CalibrationFit {
  double cost = 0.0;         // Q
  int dof = 0;               // 2N − 3
  double p_value = 1.0;      // P(χ²_dof ≥ Q)
  double cost_rho = 0.0;     // the ρ and θ parts of Q
  double cost_theta = 0.0;   //
  bool consistent = true;    // p_value ≥ significance
  std::string likely_cause;  // empty when consistent
};

// Rejects a correct model (and σ's) with probability `significance`; the unit mistakes give
// p-values below 1e-100, so 1e-3 separates them from honest σ's with room to spare.
inline constexpr double kDefaultCalibrationSignificance = 1e-3;

[[nodiscard]] CalibrationFit test_calibration_fit(
    std::span<const CalibrationPoint> points, const geometry::Pose2& initial_guess,
    const CalibrationOptions& options, const CalibrationResult& result,
    double significance = kDefaultCalibrationSignificance);

}  // namespace swarmloc::estimation
