#include <cassert>
#include <cmath>
#include <limits>

#include "swarmloc/geometry/angle.hpp"
#include "swarmloc/geometry/pose2.hpp"

namespace swarmloc::geometry {

AngleGaussian fuse_angles(std::span<const AngleGaussian> estimates) {
  assert(!estimates.empty());
  // The reference is the most certain estimate, so the wrapped residuals are small.
  std::size_t ref = 0;
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    if (estimates[i].var_rad2 <= 0.0) return {wrap_angle(estimates[i].mean_rad), 0.0};
    if (estimates[i].var_rad2 < estimates[ref].var_rad2) ref = i;
  }
  const double reference = estimates[ref].mean_rad;
  double info = 0.0;
  double weighted = 0.0;
  for (const auto& e : estimates) {
    const double w = 1.0 / e.var_rad2;
    info += w;
    weighted += w * angle_diff(e.mean_rad, reference);
  }
  return {wrap_angle(reference + weighted / info), 1.0 / info};
}

double circular_mean(std::span<const double> angles_rad, std::span<const double> weights) {
  assert(weights.empty() || weights.size() == angles_rad.size());
  double s = 0.0;
  double c = 0.0;
  for (std::size_t i = 0; i < angles_rad.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    s += w * std::sin(angles_rad[i]);
    c += w * std::cos(angles_rad[i]);
  }
  const double total = weights.empty() ? static_cast<double>(angles_rad.size()) : [&] {
    double t = 0.0;
    for (double w : weights) t += w;
    return t;
  }();
  // A resultant length below 1e-12 of the total weight means no preferred direction.
  if (angles_rad.empty() || std::hypot(s, c) <= 1e-12 * std::abs(total))
    return std::numeric_limits<double>::quiet_NaN();
  return wrap_angle(std::atan2(s, c));
}

Eigen::Vector2d polar_to_world(const Pose2& sensor, const RangeBearing& r) {
  const double beta = sensor.phi_rad + r.theta_rad;  // β = φ + θ (thesis §4.1)
  return {sensor.x_mm + r.rho_mm * std::cos(beta), sensor.y_mm + r.rho_mm * std::sin(beta)};
}

RangeBearing world_to_polar(const Pose2& sensor, const Eigen::Vector2d& target) {
  const double dx = target.x() - sensor.x_mm;
  const double dy = target.y() - sensor.y_mm;
  return {std::hypot(dx, dy), wrap_angle(std::atan2(dy, dx) - sensor.phi_rad)};
}

}  // namespace swarmloc::geometry
