// The JSON contract of `swarmloc estimate`: problem in, solution out.
// Lengths in millimetres, angles in radians. Every error names the offending field, e.g.
// "measurements[2].sigma_theta: must be > 0, got 0" or "units[1].id: duplicate id 'S2'".
#pragma once

#include <nlohmann/json.hpp>
#include <string_view>

#include "swarmloc/estimation/problem.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::plugin_host {

// The largest problem text read: 64 MiB holds the largest problem validate() accepts (10 000
// nodes, 100 000 measurements at ~150 bytes each) several times over.
inline constexpr std::size_t kMaxProblemBytes = std::size_t{64} << 20;

// Parses and validates a problem. Unknown keys are rejected (a misspelt "sigma_rh0" must not
// pass silently). Measurement angles are wrapped to [-π, π).
[[nodiscard]] hal::Result<estimation::Problem> parse_problem(std::string_view text);
[[nodiscard]] hal::Result<estimation::Problem> problem_from_json(const nlohmann::json& j);

// The inverse of problem_from_json (for simulators, tests and benchmarks that write problems).
[[nodiscard]] nlohmann::json problem_to_json(const estimation::Problem& problem);

// {"estimator": name, "units": [...], "landmarks": [...], "unresolved": [ids]}: resolved units
// (known ones included) with pose {x, y, phi} and a 3x3 cov, or pose {x, y} and a 2x2 cov when
// φ is unobservable; resolved landmarks with position {x, y} and a 2x2 cov; unresolved ids of
// units first, then landmarks, in input order.
[[nodiscard]] nlohmann::json solution_to_json(std::string_view estimator_name,
                                              const estimation::Problem& problem,
                                              const estimation::Solution& solution);

}  // namespace swarmloc::plugin_host
