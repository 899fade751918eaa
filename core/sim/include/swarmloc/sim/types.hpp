// Plain geometry types of the simulated world: millimetres and radians, world frame with
// x, y on the floor (the thesis's tile-aligned axes) and phi counter-clockwise from +x.
#pragma once

#include <cmath>
#include <numbers>

namespace swarmloc::sim {

struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double phi = 0.0;
  [[nodiscard]] Vec2 position() const { return {x, y}; }
  // A point given in this pose's frame, in the world frame.
  [[nodiscard]] Vec2 apply(Vec2 local) const {
    const double c = std::cos(phi), s = std::sin(phi);
    return {x + c * local.x - s * local.y, y + s * local.x + c * local.y};
  }
};

// Wraps to [-pi, pi) (thesis §3.4.2.2: θ' = ((θ + π) mod 2π) − π).
inline double wrap_angle(double a) {
  double r = std::fmod(a + std::numbers::pi, 2 * std::numbers::pi);
  if (r < 0) r += 2 * std::numbers::pi;
  return r - std::numbers::pi;
}

inline double distance(Vec2 a, Vec2 b) { return std::hypot(a.x - b.x, a.y - b.y); }
inline double bearing(Vec2 from, Vec2 to) { return std::atan2(to.y - from.y, to.x - from.x); }

}  // namespace swarmloc::sim
