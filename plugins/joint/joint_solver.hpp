// Joint maximum-a-posteriori estimation of every unknown unit pose and landmark position at once
//. The thesis scheme (ch. 4) localizes units one after another and fuses earlier
// estimates as if they were independent (§4.3 says so); here every range and bearing is one
// factor of a single sparse least-squares problem, so shared heading errors and correlations
// through the network are kept.
//
// Internal C++ interface of the `joint` plugin; only the C ABI crosses the .so boundary.
#pragma once

#include <cstdint>
#include <string>

#include "robust_loss.hpp"
#include "swarmloc/estimator_abi.h"

namespace swarmloc::joint {

using Loss = plugin_common::Loss;

struct Options {
  Loss loss = Loss::kNone;
  // Robust-loss scale in units of the measurement σ: whitened residuals beyond it are
  // down-weighted. 3σ keeps ~99.7 % of good measurements in the quadratic zone.
  double loss_scale = 3.0;
  int max_iterations = 50;
  // Stop when the step is below this fraction of the measurement noise (whitened units).
  double step_tolerance = 1e-4;
  // Frame of this unit is the world frame when no unit is known (thesis §3.1). Empty: the
  // first unit of the problem.
  std::string gauge_unit;
  bool compute_covariance = true;
};

// Parses a params JSON object ({"loss": "huber", "loss_scale": 3, "max_iterations": 50,
// "gauge": "S1", "covariance": true}). Unknown keys are errors. Returns false and sets
// `error` on bad input.
bool parse_options(const char* params_json, Options& options, std::string& error);

struct Report {
  int iterations = 0;
  double initial_cost = 0;  // robust cost at the sequential initialisation
  double final_cost = 0;
  std::uint32_t state_size = 0;
  std::uint32_t measurements_used = 0;
  std::uint32_t measurements_downweighted = 0;  // IRLS weight < 0.5 at the solution
  bool used_gauge = false;
};

// Solves `problem` into `out` (caller-allocated arrays, ABI contract). Returns false with a
// message naming the offending field on bad input, or the reason the solve failed.
bool solve(const swl_problem& problem, const Options& options, swl_solution& out,
           std::string& error, Report* report = nullptr);

}  // namespace swarmloc::joint
