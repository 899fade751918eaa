// Conversions between the C++ problem/solution types and the plugin C ABI structs. Both sides
// of the boundary use them: the host (Estimator::solve) to call a plugin, and a plugin written
// in C++ to read its problem and write its answer. Linked as swarmloc_estimator_abi, which
// depends on nothing but swarmloc_estimation and swarmloc_geometry.
#pragma once

#include <vector>

#include "swarmloc/estimation/problem.hpp"
#include "swarmloc/estimator_abi.h"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::plugin_host {

// Owns the C arrays of one problem; the swl_problem points into this object and into the
// Problem it was made from, which must outlive it.
class AbiProblem {
 public:
  explicit AbiProblem(const estimation::Problem& problem);
  AbiProblem(const AbiProblem&) = delete;
  AbiProblem& operator=(const AbiProblem&) = delete;
  [[nodiscard]] const swl_problem* get() const { return &problem_; }

 private:
  std::vector<swl_unit> units_;
  std::vector<swl_landmark> landmarks_;
  std::vector<swl_measurement> measurements_;
  swl_problem problem_{};
};

// Caller-allocated output arrays for one solve, zero-initialised (everything unresolved).
class AbiSolution {
 public:
  AbiSolution(std::size_t unit_count, std::size_t landmark_count);
  [[nodiscard]] swl_solution* get() { return &solution_; }
  // Checks what the plugin wrote (resolution codes, finite numbers) and converts it.
  // `plugin` names the library in errors.
  [[nodiscard]] hal::Result<estimation::Solution> to_solution(std::string_view plugin) const;

 private:
  std::vector<swl_unit_estimate> units_;
  std::vector<swl_landmark_estimate> landmarks_;
  swl_solution solution_{};
};

// Plugin side: the C problem as a C++ Problem (ids copied, indices checked, then validated
// like a parsed JSON problem).
[[nodiscard]] hal::Result<estimation::Problem> problem_from_abi(const swl_problem& problem);

// Plugin side: writes a C++ Solution into the caller's arrays (sizes from the problem).
void solution_to_abi(const estimation::Solution& solution, const swl_problem& problem,
                     swl_solution& out);

}  // namespace swarmloc::plugin_host
