// Per-unit sensor noise, from the thesis characterization (§3.4.2).
//
// LiDAR: d_M[cm] = k·d[mm] + b + N(0, σ_dM(d)²) (eq. 3.1), σ_dM linearly interpolated from
// a table over the true distance (Fig. 3.16: minimum near 1014.4 mm, local maxima near
// 4062.4, 6196 and 8634.4 mm). A return too weak for the receiver reads 1 cm (§5.1.2).
// Angle: θ_m = θ + N(0, σ_θ(d)²), σ_θ ≤ 0.003 rad, mostly ~0.002 (Fig. 3.20).
// The table values are read off the thesis figures, not published numbers: Sensor 1 is
// noisier than Sensor 2 (§3.4.2.1), which gives the §5.1.2 individual RMSEs of 0.5–1 % (S1)
// and 0.25–0.75 % (S2) of range.
#pragma once

#include <random>
#include <string>
#include <utility>
#include <vector>

#include "swarmloc/hal/result.hpp"

namespace swarmloc::sim {

// Piecewise-linear table y(x), constant beyond its ends. Points sorted by x, x strictly rising.
class Table {
 public:
  Table() = default;
  static hal::Result<Table> create(std::vector<std::pair<double, double>> points, std::string_view what);
  [[nodiscard]] double at(double x) const;
  [[nodiscard]] const std::vector<std::pair<double, double>>& points() const { return points_; }

 private:
  std::vector<std::pair<double, double>> points_;
};

struct UnitNoise {
  std::string name;
  double lidar_k = 0.1;          // cm per mm
  double lidar_b_cm = 0.0;       // cm
  Table lidar_sigma_cm;          // σ_dM [cm] over true distance [mm]
  Table angle_sigma_rad;         // σ_θ [rad] over distance [mm]
  double weak_return_rate = 0.0; // chance a cylinder return at >= 5 m reads 1 cm (scaled by (d/5 m)² below)
  int servo_zero_step = 2048;    // encoder step at 0 rad (2037 S1, 2052 S2, §3.4.2.2)
  // The camera's readout + ISP + USB latency: uvcvideo stamps a frame when its first payload
  // reaches the host, this long after the end of exposure (per frame: mean ± N(0, jitter²)).
  double camera_latency_ms = 25.0;
  double camera_latency_jitter_ms = 2.0;

  // σ of the range after mapping back to millimetres: σ_dm = σ_dM / k (§3.4.2.1).
  [[nodiscard]] double range_sigma_mm(double d_mm) const { return lidar_sigma_cm.at(d_mm) / lidar_k; }
  // Inverse of the linear model: the distance in mm a raw reading in cm stands for.
  [[nodiscard]] double distance_mm_from_cm(double d_cm) const { return (d_cm - lidar_b_cm) / lidar_k; }
};

// The two characterized units of the thesis (LiDAR models from §3.4.2.1, zero steps §3.4.2.2).
UnitNoise thesis_sensor1();
UnitNoise thesis_sensor2();
// By preset name: "thesis-S1", "thesis-S2", "ideal" (tiny noise, for tests).
hal::Result<UnitNoise> noise_preset(std::string_view name);

}  // namespace swarmloc::sim
