// A unit's pose from two of its own readings of two placed nodes A and B: in the unit's frame
// the readings are the points a = ρa(cos θa, sin θa) and b; the rigid motion taking (a, b)
// onto (A, B) is the unit's pose, φ = atan2(B − A) − atan2(b − a), p = ((A − R a) + (B − R b))/2
// (the thesis's inter-calibration, eqs. 3.5/3.6, with two placed targets instead of one
// mutual pair). Shared by the plugins that bootstrap units nobody has placed yet.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "swarmloc/geometry/angle.hpp"

namespace swarmloc::plugin_common {

// z = (ρa, θa, ρb, θb, Ax, Ay, Bx, By) → (x, y, φ).
inline Eigen::Vector3d two_point_pose(const Eigen::Matrix<double, 8, 1>& z) {
  const Eigen::Vector2d pa(z(0) * std::cos(z(1)), z(0) * std::sin(z(1)));
  const Eigen::Vector2d pb(z(2) * std::cos(z(3)), z(2) * std::sin(z(3)));
  const Eigen::Vector2d wa(z(4), z(5)), wb(z(6), z(7));
  const double phi = geometry::wrap_angle(std::atan2(wb.y() - wa.y(), wb.x() - wa.x()) -
                                          std::atan2(pb.y() - pa.y(), pb.x() - pa.x()));
  const Eigen::Rotation2Dd r(phi);
  const Eigen::Vector2d p = 0.5 * ((wa - r * pa) + (wb - r * pb));
  return Eigen::Vector3d(p.x(), p.y(), phi);
}

}  // namespace swarmloc::plugin_common
