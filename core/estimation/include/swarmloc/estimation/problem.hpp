// The collaborative-localization problem every estimator solves, in C++ form:
// units (some with known poses), standalone landmarks and range-bearing measurements between
// them. The JSON reader (swarmloc/plugin_host/problem_json.hpp) and the plugin ABI conversion
// both produce and consume exactly these types.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "swarmloc/geometry/gaussian.hpp"

namespace swarmloc::estimation {

struct UnitSpec {
  std::string id;
  // Set for a known unit; a zero covariance means the pose is exact.
  std::optional<geometry::PoseGaussian> pose;
};

struct LandmarkSpec {
  std::string id;
};

// One range-bearing measurement. `from` indexes units; `to` indexes nodes: 0..units-1 are
// units, units.. are landmarks (the ABI's convention). ρ is centre to centre with the sensor
// model already applied; θ is the bearing in the measuring unit's frame.
struct Measurement {
  std::uint32_t from = 0;
  std::uint32_t to = 0;
  double rho_mm = 0.0;
  double theta_rad = 0.0;
  double sigma_rho_mm = 0.0;
  double sigma_theta_rad = 0.0;
  double t_s = 0.0;
};

struct Problem {
  std::vector<UnitSpec> units;
  std::vector<LandmarkSpec> landmarks;
  std::vector<Measurement> measurements;
  double t_s = 0.0;

  [[nodiscard]] std::size_t node_count() const { return units.size() + landmarks.size(); }
  [[nodiscard]] bool is_landmark(std::uint32_t node) const { return node >= units.size(); }
  [[nodiscard]] const std::string& node_id(std::uint32_t node) const {
    return is_landmark(node) ? landmarks[node - units.size()].id : units[node].id;
  }
};

enum class Resolution : std::int32_t {
  unresolved = 0,     // no path to a known unit
  position_only = 1,  // x, y only: φ cannot be observed (nothing usable measured from it)
  full_pose = 2,
};

struct UnitEstimate {
  Resolution resolution = Resolution::unresolved;
  // For position_only, pose.mean.phi_rad is 0 and the φ row/column of cov are zero.
  geometry::PoseGaussian pose;
  // The estimator returned a NaN or infinite pose: `resolution` is unresolved, `pose` unset.
  // The other units of the same solution stand (the base counts it and publishes nothing new).
  bool non_finite = false;
};

struct LandmarkEstimate {
  Resolution resolution = Resolution::unresolved;  // unresolved or position_only
  geometry::Gaussian2 position;
  bool non_finite = false;  // as UnitEstimate::non_finite
};

// Index-aligned with Problem::units and Problem::landmarks.
struct Solution {
  std::vector<UnitEstimate> units;
  std::vector<LandmarkEstimate> landmarks;
};

}  // namespace swarmloc::estimation
