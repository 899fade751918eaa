// The angular σ(d) of thesis §3.4.2.2: the standard deviation of a unit's bearing readings,
// characterized against a landmark at known distances (Fig. 3.20) and linearly interpolated
// by the estimated distance to the landmark being measured; N repeated readings of one
// bearing give the posterior of eq. 3.6 (circular mean, σ²/N). Measurements then carry σθ
// from the unit's own characterization.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "swarmloc/hal/result.hpp"
#include "swarmloc/sensing/interpolated_table.hpp"

namespace swarmloc::sensing {

struct BearingEstimate {
  std::size_t n = 0;
  double theta_rad = 0.0;    // circular mean, wrapped to [-π, π)
  double variance_rad2 = 0;  // σθ(d)² / N (eq. 3.6)
  [[nodiscard]] double sigma_rad() const;
};

struct AngularSigmaModel {
  std::string unit;                    // "S1"
  InterpolatedTable sigma_rad{0.002};  // σθ [rad] of one reading vs distance [mm]

  [[nodiscard]] double sigma_at(double distance_mm) const { return sigma_rad.at(distance_mm); }
  // eq. 3.6 over repeated readings (rad) of one bearing, σθ interpolated at `distance_mm`.
  [[nodiscard]] hal::Result<BearingEstimate> estimate(std::span<const double> theta_rad,
                                                      double distance_mm) const;
  [[nodiscard]] hal::Status validate() const;

  // The thesis units' tables are data: thesis_characterization() (sensor_characterization.hpp).
};

// One characterization position: the true distance and the bearings read there.
struct AngularSample {
  double distance_mm = 0.0;
  std::vector<double> theta_rad;
};

// σθ per distance = sample standard deviation (N − 1) of the readings about their circular
// mean; distances must be distinct, each with at least `min_readings` readings.
[[nodiscard]] hal::Result<AngularSigmaModel> characterize_angular(
    std::string unit, std::span<const AngularSample> samples, std::size_t min_readings = 2);

// YAML: {unit, sigma_rad: [[mm, rad], ...]}.
[[nodiscard]] std::string to_yaml(const AngularSigmaModel& m);
[[nodiscard]] hal::Result<AngularSigmaModel> angular_sigma_from_yaml(
    const std::string& text, std::string_view source = "yaml");
[[nodiscard]] hal::Result<AngularSigmaModel> load_angular_sigma(const std::filesystem::path& path);

}  // namespace swarmloc::sensing
