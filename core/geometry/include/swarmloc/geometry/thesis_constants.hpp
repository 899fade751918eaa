// The physical constants of the thesis's sensor unit and landmark, one place for all layers of
// core (simulator, sensor models, vision, control). Per-unit characterizations (LiDAR lines,
// σ tables, zero steps) are data: configs/sensors/thesis-S*.yaml. The servo's 4096 steps a
// revolution are the XL430's, defined with its driver (dynamixel/angle.hpp: dxl::
// kStepsPerRevolution, dxl::kRadPerStep), which sits below core.
#pragma once

#include <numbers>

namespace swarmloc::geometry {

// The cylindrical landmark: diameter 0.106 m, height 0.2 m (§3.2.2); the radius 53 mm is added
// to LiDAR distances to reach the centre and offsets the ground truth of §5.1.1.
inline constexpr double kLandmarkDiameterMm = 106.0;
inline constexpr double kLandmarkRadiusMm = kLandmarkDiameterMm / 2.0;
inline constexpr double kLandmarkHeightMm = 200.0;

// The See3CAM_130's horizontal field of view, 60.2° (§3.2.1).
inline constexpr double kCameraHfovDeg = 60.2;
inline constexpr double kCameraHfovRad = kCameraHfovDeg * std::numbers::pi / 180.0;

}  // namespace swarmloc::geometry
