// The LiDAR range model of thesis §3.4.2.1: a reading d_M [cm] of a true distance d [mm] is
// d_M = f(d) + ε = k·d + b + ε, ε ~ N(0, σ_dM(d)²) with σ_dM interpolated from the
// characterization table; f⁻¹ maps readings to millimetres; N repeated readings give the
// posterior N(μ_d, σ_d²) of eq. 3.5; the range to a landmark centre is ρ = d + R.
#pragma once

#include <filesystem>
#include <span>
#include <string>

#include "swarmloc/geometry/thesis_constants.hpp"
#include "swarmloc/hal/result.hpp"
#include "swarmloc/sensing/interpolated_table.hpp"

namespace swarmloc::sensing {

using geometry::kLandmarkRadiusMm;

struct RangeEstimate {
  std::size_t n = 0;           // readings used
  double mean_reading_cm = 0;  // μ
  double distance_mm = 0;      // μ_d = (μ − b)/k, to the landmark surface
  double variance_mm2 = 0;     // σ_d² = σ_dM² / (k² N)
  double rho_mm = 0;           // ρ = μ_d + R, to the landmark centre
  [[nodiscard]] double sigma_mm() const;
};

struct LidarModel {
  std::string unit;                 // "S1"
  double k = 0.1;                   // cm per mm
  double b = 0.0;                   // cm
  InterpolatedTable sigma_cm{2.5};  // σ_dM [cm] of one reading vs true distance [mm]
  double landmark_radius_mm = kLandmarkRadiusMm;

  [[nodiscard]] double reading_cm(double distance_mm) const { return k * distance_mm + b; }  // f
  [[nodiscard]] double to_mm(double reading_cm) const { return (reading_cm - b) / k; }  // f⁻¹
  [[nodiscard]] double sigma_reading_cm(double distance_mm) const {
    return sigma_cm.at(distance_mm);
  }
  // σ_dm = (df⁻¹/dx)·σ_dM = σ_dM / k, in mm (§3.4.2.1, after eq. 3.5).
  [[nodiscard]] double sigma_mm(double distance_mm) const {
    return sigma_reading_cm(distance_mm) / k;
  }
  // eq. 3.5 over repeated readings of one true distance (valid readings only; the caller
  // drops invalid ones). σ_dM is interpolated at the mapped mean, as in the thesis.
  [[nodiscard]] hal::Result<RangeEstimate> estimate(std::span<const double> readings_cm) const;

  [[nodiscard]] hal::Status validate() const;

  // The thesis units' models are data: thesis_characterization() (sensor_characterization.hpp).
};

// YAML: {unit, k, b, landmark_radius_mm, sigma_cm: [[mm, cm], ...]}.
[[nodiscard]] std::string to_yaml(const LidarModel& m);
[[nodiscard]] hal::Result<LidarModel> lidar_model_from_yaml(const std::string& text,
                                                            std::string_view source = "yaml");
[[nodiscard]] hal::Result<LidarModel> load_lidar_model(const std::filesystem::path& path);
[[nodiscard]] hal::Status save_lidar_model(const LidarModel& m, const std::filesystem::path& path);

}  // namespace swarmloc::sensing
