// A planar pose (x, y, φ) in millimetres and radians, and the polar-to-world transform of the
// thesis (eq. 4.9–4.11).
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "swarmloc/geometry/angle.hpp"

namespace swarmloc::geometry {

struct Pose2 {
  double x_mm = 0.0;
  double y_mm = 0.0;
  double phi_rad = 0.0;

  [[nodiscard]] Eigen::Vector2d position() const { return {x_mm, y_mm}; }
  [[nodiscard]] Eigen::Vector3d vector() const { return {x_mm, y_mm, phi_rad}; }
  [[nodiscard]] static Pose2 from_vector(const Eigen::Vector3d& v) {
    return {v.x(), v.y(), wrap_angle(v.z())};
  }
  // A point given in this pose's frame (mm), in the world frame.
  [[nodiscard]] Eigen::Vector2d to_world(const Eigen::Vector2d& local) const {
    const double c = std::cos(phi_rad), s = std::sin(phi_rad);
    return {x_mm + c * local.x() - s * local.y(), y_mm + s * local.x() + c * local.y()};
  }
};

// Euclidean distance (mm) and world-frame bearing (rad, from +x, not wrapped) between points.
[[nodiscard]] inline double distance(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return std::hypot(a.x() - b.x(), a.y() - b.y());
}
[[nodiscard]] inline double bearing(const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
  return std::atan2(to.y() - from.y(), to.x() - from.x());
}

// Range ρ (mm) and bearing θ (rad, in the sensor frame) of a landmark.
struct RangeBearing {
  double rho_mm = 0.0;
  double theta_rad = 0.0;
};

// Eq. 4.11: x = [ρ cos(φ+θ) + u, ρ sin(φ+θ) + v].
[[nodiscard]] Eigen::Vector2d polar_to_world(const Pose2& sensor, const RangeBearing& r);

// Eq. 3.7: the range and bearing a sensor at `sensor` measures to a point at `target`
// (bearing wrapped to [-π, π)).
[[nodiscard]] RangeBearing world_to_polar(const Pose2& sensor, const Eigen::Vector2d& target);

}  // namespace swarmloc::geometry
