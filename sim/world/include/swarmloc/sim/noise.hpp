// Per-unit sensor noise of the simulated world, built from the unit's characterization
// (thesis §3.4.2; the thesis units are configs/sensors/thesis-S1.yaml and thesis-S2.yaml).
//
// LiDAR: d_M[cm] = k·d[mm] + b + N(0, σ_dM(d)²) (eq. 3.1), σ_dM linearly interpolated from
// the unit's table over the true distance (Fig. 3.16). A return too weak for the receiver
// reads 1 cm (§5.1.2). Angle: θ_m = θ + N(0, σ_θ(d)²) (Fig. 3.20).
#pragma once

#include <string>
#include <string_view>

#include "swarmloc/hal/result.hpp"
#include "swarmloc/sensing/angular_sigma.hpp"
#include "swarmloc/sensing/lidar_model.hpp"
#include "swarmloc/sensing/sensor_characterization.hpp"

namespace swarmloc::sim {

struct UnitNoise {
  std::string name;
  // Noiseless unless set: k, b and σ_dM [cm] over true distance [mm]; σ_θ [rad] over distance.
  sensing::LidarModel lidar{
      .unit = {}, .k = 0.1, .b = 0.0, .sigma_cm = sensing::InterpolatedTable(0.0)};
  sensing::AngularSigmaModel angle{.unit = {}, .sigma_rad = sensing::InterpolatedTable(0.0)};
  double weak_return_rate =
      0.0;  // chance a cylinder return at >= 5 m reads 1 cm (scaled by (d/5 m)² below)
  int servo_zero_step = 2048;  // encoder step at 0 rad (§3.4.2.2)
  // The camera's readout + ISP + USB latency: uvcvideo stamps a frame when its first payload
  // reaches the host, this long after the end of exposure (per frame: mean ± N(0, jitter²)).
  double camera_latency_ms = 25.0;
  double camera_latency_jitter_ms = 2.0;

  // σ of the range after mapping back to millimetres: σ_dm = σ_dM / k (§3.4.2.1).
  [[nodiscard]] double range_sigma_mm(double d_mm) const { return lidar.sigma_mm(d_mm); }
  // Inverse of the linear model: the distance in mm a raw reading in cm stands for.
  [[nodiscard]] double distance_mm_from_cm(double d_cm) const { return lidar.to_mm(d_cm); }
};

// The noise of a unit with this characterization, named `name`.
[[nodiscard]] UnitNoise unit_noise(const sensing::SensorCharacterization& c, std::string name);
// By preset name: "thesis-S1", "thesis-S2" (the thesis unit files), "ideal" (tiny noise, for
// tests).
[[nodiscard]] hal::Result<UnitNoise> noise_preset(std::string_view name);

}  // namespace swarmloc::sim
