#include "swarmloc/vision/paint.hpp"

namespace swarmloc::vision {

BgrF hsv_to_bgr(int h, int s, int v, double value_scale) noexcept {
  const double hue_deg = h * 2.0, sat = s / 255.0, val = std::clamp(v * value_scale, 0.0, 255.0);
  const double chroma = val * sat;
  const double sector = std::fmod(hue_deg / 60.0, 6.0);  // hue wraps past 179
  const double x = chroma * (1 - std::abs(std::fmod(sector, 2.0) - 1));
  double r = 0, g = 0, b = 0;
  if (sector < 1) {
    r = chroma;
    g = x;
  } else if (sector < 2) {
    r = x;
    g = chroma;
  } else if (sector < 3) {
    g = chroma;
    b = x;
  } else if (sector < 4) {
    g = x;
    b = chroma;
  } else if (sector < 5) {
    r = x;
    b = chroma;
  } else {
    r = chroma;
    b = x;
  }
  const double m = val - chroma;
  return {b + m, g + m, r + m};
}

}  // namespace swarmloc::vision
