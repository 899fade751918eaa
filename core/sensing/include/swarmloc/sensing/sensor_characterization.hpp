// One sensor unit's characterization (thesis §3.4.2) as one data file: the LiDAR range model
// (k, b, σ_dM table, §3.4.2.1), the bearing σ table (§3.4.2.2), the weak-return rate the
// cylindrical landmark causes (§5.1.2) and the servo's calibrated zero step (§3.4.2.2).
// The thesis's two units are configs/sensors/thesis-S1.yaml and thesis-S2.yaml, embedded in
// the build: every user of "Sensor 1" or "Sensor 2" (simulator, LiDAR twin, unit model) reads
// them through thesis_characterization().
//
//   unit: S1
//   lidar: {k: 0.1007, b: 2.6578, sigma_cm: [[404.8, 7.5], ...], weak_return_rate: 0.01}
//   angle: {sigma_rad: [[304.8, 0.0045], ...]}
//   servo: {zero_step: 2037}
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "swarmloc/hal/result.hpp"
#include "swarmloc/sensing/angular_sigma.hpp"
#include "swarmloc/sensing/lidar_model.hpp"

namespace swarmloc::sensing {

struct SensorCharacterization {
  std::string unit;
  LidarModel lidar;
  AngularSigmaModel angle;
  double weak_return_rate = 0.0;  // chance a cylinder return at 5 m reads 1 cm, in [0, 1]
  int servo_zero_step = 2048;     // encoder step at 0 rad, in [0, 4095]
};

// Errors name `source`, the line and the key ("thesis-S1.yaml:5: lidar.k: missing"); unknown
// keys are refused.
[[nodiscard]] hal::Result<SensorCharacterization> characterization_from_yaml(
    const std::string& text, std::string_view source);
[[nodiscard]] hal::Result<SensorCharacterization> load_characterization(
    const std::filesystem::path& path);

// The thesis units by name, "S1" or "S2" (also "thesis-S1", "thesis-S2"); not_found otherwise.
[[nodiscard]] hal::Result<SensorCharacterization> thesis_characterization(std::string_view unit);
[[nodiscard]] std::vector<std::string> thesis_units();

}  // namespace swarmloc::sensing
