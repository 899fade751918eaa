#include "swarmloc/sim/noise.hpp"

#include <fmt/format.h>

namespace swarmloc::sim {

UnitNoise unit_noise(const sensing::SensorCharacterization& c, std::string name) {
  UnitNoise n;
  n.name = std::move(name);
  n.lidar = c.lidar;
  n.angle = c.angle;
  n.weak_return_rate = c.weak_return_rate;
  n.servo_zero_step = c.servo_zero_step;
  return n;
}

hal::Result<UnitNoise> noise_preset(std::string_view name) {
  if (name == "ideal") {
    UnitNoise n;
    n.name = "ideal";
    n.lidar.sigma_cm = sensing::InterpolatedTable(0.01);
    n.angle.sigma_rad = sensing::InterpolatedTable(1e-5);
    return n;
  }
  if (name.starts_with("thesis-")) {
    auto c = sensing::thesis_characterization(name);
    if (c) return unit_noise(*c, std::string(name));
    if (c.error().kind != hal::ErrorKind::not_found) return std::move(c).error();
  }
  return hal::make_error(
      hal::ErrorKind::not_found,
      fmt::format("noise preset '{}' unknown (known: thesis-S1, thesis-S2, ideal)", name));
}

}  // namespace swarmloc::sim
