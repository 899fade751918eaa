// The input and output of `swarmloc calibrate` (sensor pose calibration, thesis §3.4.3):
// {
//   "initial": {"x": -100, "y": -100, "phi": 0},      // the guess, e.g. from floor tiles
//   "sigma_rho": 25.0, "sigma_theta": 0.002,          // defaults for every point (optional)
//   "max_iterations": 100,                            // optional
//   "points": [ {"landmark": {"x": 500, "y": 0}, "rho": 605.2, "theta": 0.171,
//                "sigma_rho": 30.0, "sigma_theta": 0.003}, ... ]   // per-point σ optional
// }
// One entry per reading; repeated readings at one landmark position are separate entries.
// Errors name the field ("points[4].sigma_rho: missing (and no top-level default)").
#pragma once

#include <nlohmann/json.hpp>
#include <string_view>
#include <vector>

#include "swarmloc/estimation/calibration.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::plugin_host {

struct CalibrationInput {
  geometry::Pose2 initial;
  std::vector<estimation::CalibrationPoint> points;
  estimation::CalibrationOptions options;
};

[[nodiscard]] hal::Result<CalibrationInput> parse_calibration_input(std::string_view text);

// {"pose": {x, y, phi}, "cov": 3x3, "sigma": {x, y, phi}, "iterations", "cost", "dof",
//  "residuals": [{"rho", "theta"}...]}
[[nodiscard]] nlohmann::json calibration_result_to_json(const estimation::CalibrationResult& r);

// The χ² test: {"cost", "dof", "p_value", "significance", "cost_rho", "cost_theta",
// "consistent", "likely_cause" (only when not consistent)}.
[[nodiscard]] nlohmann::json calibration_fit_to_json(const estimation::CalibrationFit& fit,
                                                     double significance);

}  // namespace swarmloc::plugin_host
