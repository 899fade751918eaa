#include "swarmloc/sim/noise.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace swarmloc::sim {

hal::Result<Table> Table::create(std::vector<std::pair<double, double>> points, std::string_view what) {
  if (points.empty()) return hal::make_error(hal::ErrorKind::invalid_argument, fmt::format("{}: table is empty", what));
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!std::isfinite(points[i].first) || !std::isfinite(points[i].second))
      return hal::make_error(hal::ErrorKind::invalid_argument, fmt::format("{}[{}]: not a finite number", what, i));
    if (i > 0 && points[i].first <= points[i - 1].first)
      return hal::make_error(hal::ErrorKind::invalid_argument,
                             fmt::format("{}[{}]: x = {} does not rise above {}", what, i, points[i].first,
                                         points[i - 1].first));
  }
  Table t;
  t.points_ = std::move(points);
  return t;
}

double Table::at(double x) const {
  if (points_.empty()) return 0.0;
  if (x <= points_.front().first) return points_.front().second;
  if (x >= points_.back().first) return points_.back().second;
  auto hi = std::upper_bound(points_.begin(), points_.end(), x, [](double v, const auto& p) { return v < p.first; });
  auto lo = hi - 1;
  const double f = (x - lo->first) / (hi->first - lo->first);
  return lo->second + f * (hi->second - lo->second);
}

namespace {
Table must(std::vector<std::pair<double, double>> pts) { return std::move(Table::create(std::move(pts), "preset")).value(); }
}  // namespace

UnitNoise thesis_sensor1() {
  UnitNoise n;
  n.name = "thesis-S1";
  n.lidar_k = 0.1007;  // f1(x) = 0.1007x + 2.6578 (§3.4.2.1)
  n.lidar_b_cm = 2.6578;
  n.lidar_sigma_cm = must({{404.8, 4.0}, {709.6, 2.2}, {1014.4, 1.2}, {2000, 1.8}, {3000, 2.4}, {4062.4, 3.4},
                           {5000, 3.0}, {6196, 4.2}, {7000, 4.0}, {8634.4, 6.0}, {10158.4, 8.0}});
  n.angle_sigma_rad = must({{500, 0.0030}, {1000, 0.0018}, {3000, 0.0019}, {6000, 0.0023}, {10000, 0.0029}});
  n.weak_return_rate = 0.01;  // S1 produced the negative (1 cm) outliers (§5.1.2)
  n.servo_zero_step = 2037;
  return n;
}

UnitNoise thesis_sensor2() {
  UnitNoise n;
  n.name = "thesis-S2";
  n.lidar_k = 0.1004;  // f2(x) = 0.1004x - 1.1067 (§3.4.2.1)
  n.lidar_b_cm = -1.1067;
  n.lidar_sigma_cm = must({{404.8, 3.0}, {709.6, 1.6}, {1014.4, 0.8}, {2000, 1.1}, {3000, 1.4}, {4062.4, 2.2},
                           {5000, 2.0}, {6196, 2.8}, {7000, 2.7}, {8634.4, 4.2}, {10158.4, 6.0}});
  n.angle_sigma_rad = must({{500, 0.0025}, {1000, 0.0015}, {3000, 0.0016}, {6000, 0.0019}, {10000, 0.0025}});
  n.weak_return_rate = 0.002;
  n.servo_zero_step = 2052;
  return n;
}

hal::Result<UnitNoise> noise_preset(std::string_view name) {
  if (name == "thesis-S1") return thesis_sensor1();
  if (name == "thesis-S2") return thesis_sensor2();
  if (name == "ideal") {
    UnitNoise n;
    n.name = "ideal";
    n.lidar_sigma_cm = must({{0, 0.01}});
    n.angle_sigma_rad = must({{0, 1e-5}});
    return n;
  }
  return hal::make_error(hal::ErrorKind::not_found,
                         fmt::format("noise preset '{}' unknown (known: thesis-S1, thesis-S2, ideal)", name));
}

}  // namespace swarmloc::sim
