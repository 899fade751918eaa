// Painting primitives of the two frame renderers, render_scene (synthetic detector scenes) and
// sim::World::render (the world simulator's camera): colour conversion before rounding, 8-bit
// saturation and the shading of a cylinder lit from the camera side.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace swarmloc::vision {

// BGR in 0..255 before it is rounded to 8 bits: shading and colour-space conversions work on
// it, and only the pixel written is rounded.
struct BgrF {
  double b = 0, g = 0, r = 0;
};

// OpenCV HSV (h 0..179, two degrees a unit; s and v 0..255) to BGR, with the value scaled by
// value_scale first (and clamped to 255): that colour on a surface lit value_scale as bright.
[[nodiscard]] BgrF hsv_to_bgr(int h, int s, int v, double value_scale = 1.0) noexcept;

[[nodiscard]] inline std::uint8_t sat8(double v) noexcept {
  return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
}

// A cylinder's brightness across its silhouette, x_norm from −1 (left edge) through 0 (axis) to
// 1: Lambertian, lit from the camera side, 1 on the axis and 1 − edge_darkening at the edges.
[[nodiscard]] inline double cylinder_shade(double x_norm, double edge_darkening) noexcept {
  return (1.0 - edge_darkening) + edge_darkening * std::sqrt(1.0 - x_norm * x_norm);
}

}  // namespace swarmloc::vision
