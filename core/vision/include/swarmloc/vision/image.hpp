// A borrowed view of one camera frame, and the per-pixel colour conversions the detector
// needs. Conversions are bit-exact re-implementations of OpenCV's 8-bit ones so that a colour
// model tuned with OpenCV tools (or the baseline detector) means the same thing here.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <span>
#include <string>

#include "swarmloc/hal/result.hpp"
#include "swarmloc/hal/video.hpp"

namespace swarmloc::vision {

using hal::PixelFormat;

struct ImageView {
  const std::uint8_t* data = nullptr;
  PixelFormat format = PixelFormat::bgr24;
  int width = 0;
  int height = 0;
  int stride = 0;  // bytes per row

  // BGR24, YUYV and UYVY are what the detector samples from; others are refused.
  [[nodiscard]] hal::Status validate(std::size_t size_bytes) const;
};

// A view of an uncompressed camera frame (MJPEG must be decoded first: see devices/camera).
[[nodiscard]] hal::Result<ImageView> view_of(const hal::FrameView& frame);

// Bytes per pixel of an uncompressed format, 0 for compressed ones.
[[nodiscard]] int bytes_per_pixel(PixelFormat f) noexcept;

struct Bgr {
  std::uint8_t b = 0, g = 0, r = 0;
};
struct Hsv {
  std::uint8_t h = 0;  // OpenCV convention: [0, 179], 2 degrees per unit
  std::uint8_t s = 0;  // [0, 255]
  std::uint8_t v = 0;  // [0, 255]
};

namespace detail {
// OpenCV's RGB2HSV_b tables (modules/imgproc/src/color_hsv.simd.hpp): hsv_shift = 12,
// sdiv[v] = round((255 << 12) / v), hdiv[d] = round((180 << 12) / (6 d)); integer rounding
// here equals OpenCV's saturate_cast of the double quotient (no exact halves occur).
inline constexpr int kHsvShift = 12;
struct HsvTables {
  std::array<int, 256> sdiv{};
  std::array<int, 256> hdiv{};
};
inline constexpr HsvTables kHsvTables = [] {
  HsvTables t;
  for (int i = 1; i < 256; ++i) {
    t.sdiv[static_cast<std::size_t>(i)] = ((255 << kHsvShift) + i / 2) / i;
    t.hdiv[static_cast<std::size_t>(i)] = ((180 << kHsvShift) + 3 * i) / (6 * i);
  }
  return t;
}();
inline int hsv_saturation(int v, int diff) noexcept {
  return (diff * kHsvTables.sdiv[static_cast<std::size_t>(v)] + (1 << (kHsvShift - 1))) >>
         kHsvShift;
}
inline int hsv_hue(int b, int g, int r, int v, int diff) noexcept {
  int h;
  if (v == r)
    h = g - b;
  else if (v == g)
    h = b - r + 2 * diff;
  else
    h = r - g + 4 * diff;
  h = (h * kHsvTables.hdiv[static_cast<std::size_t>(diff)] + (1 << (kHsvShift - 1))) >> kHsvShift;
  return h < 0 ? h + 180 : h;
}
}  // namespace detail

// Same result as cv::cvtColor(COLOR_BGR2HSV) on 8-bit input.
[[nodiscard]] inline Hsv bgr_to_hsv(Bgr c) noexcept {
  const int b = c.b, g = c.g, r = c.r;
  const int v = std::max(std::max(r, g), b);
  const int diff = v - std::min(std::min(r, g), b);
  return Hsv{static_cast<std::uint8_t>(detail::hsv_hue(b, g, r, v, diff)),
             static_cast<std::uint8_t>(detail::hsv_saturation(v, diff)),
             static_cast<std::uint8_t>(v)};
}
// Inverse, for rendering test scenes: hue in [0, 179].
[[nodiscard]] Bgr hsv_to_bgr(Hsv c) noexcept;

// ITU-R BT.601 limited range, the matrix OpenCV's COLOR_YUV2BGR_UYVY/YUYV uses (20-bit
// fixed point, the same rounding; modules/imgproc/src/color_yuv.simd.hpp).
[[nodiscard]] inline Bgr yuv_to_bgr(std::uint8_t y8, std::uint8_t u8, std::uint8_t v8) noexcept {
  constexpr int kShift = 20;
  constexpr int kCY = 1220542, kCUB = 2116026, kCUG = -409993, kCVG = -852492, kCVR = 1673527;
  const int y = std::max(0, int{y8} - 16) * kCY;
  const int u = int{u8} - 128;
  const int v = int{v8} - 128;
  constexpr int kHalf = 1 << (kShift - 1);
  const auto sat = [](int x) { return static_cast<std::uint8_t>(std::clamp(x >> kShift, 0, 255)); };
  return Bgr{sat(y + kHalf + kCUB * u), sat(y + kHalf + kCVG * v + kCUG * u),
             sat(y + kHalf + kCVR * v)};
}
struct Yuv {
  std::uint8_t y = 16, u = 128, v = 128;
};
[[nodiscard]] Yuv bgr_to_yuv(Bgr c) noexcept;

// The colour of one pixel of `img` (no bounds check: the caller keeps x, y inside).
[[nodiscard]] inline Bgr pixel_bgr(const ImageView& img, int x, int y) noexcept {
  const std::uint8_t* row = img.data + static_cast<std::ptrdiff_t>(y) * img.stride;
  switch (img.format) {
    case PixelFormat::bgr24: {
      const std::uint8_t* p = row + 3 * x;
      return Bgr{p[0], p[1], p[2]};
    }
    case PixelFormat::yuyv: {  // Y0 U Y1 V: two pixels share one U and one V
      const std::uint8_t* p = row + 2 * (x & ~1);
      return yuv_to_bgr(p[(x & 1) ? 2 : 0], p[1], p[3]);
    }
    case PixelFormat::uyvy: {  // U Y0 V Y1
      const std::uint8_t* p = row + 2 * (x & ~1);
      return yuv_to_bgr(p[(x & 1) ? 3 : 1], p[0], p[2]);
    }
    case PixelFormat::gray8: {
      const std::uint8_t g = row[x];
      return Bgr{g, g, g};
    }
    case PixelFormat::mjpeg:
      break;
  }
  return Bgr{};
}

// An inclusive H/S/V box. Hue wraps: {h_min 170, h_max 10} is red across 179 -> 0.
struct HsvRange {
  std::uint8_t h_min = 0, h_max = 179;
  std::uint8_t s_min = 0, s_max = 255;
  std::uint8_t v_min = 0, v_max = 255;

  [[nodiscard]] bool contains_hue(int h) const noexcept {
    return h_min <= h_max ? (h >= h_min && h <= h_max) : (h >= h_min || h <= h_max);
  }
  [[nodiscard]] bool contains(Hsv c) const noexcept {
    return contains_hue(c.h) && c.s >= s_min && c.s <= s_max && c.v >= v_min && c.v <= v_max;
  }
  // contains(bgr_to_hsv(c)), computing hue and saturation only when V and S pass.
  [[nodiscard]] bool contains_bgr(Bgr c) const noexcept {
    const int b = c.b, g = c.g, r = c.r;
    const int v = std::max(std::max(r, g), b);
    if (v < v_min || v > v_max) return false;
    const int diff = v - std::min(std::min(r, g), b);
    const int s = detail::hsv_saturation(v, diff);
    if (s < s_min || s > s_max) return false;
    return contains_hue(detail::hsv_hue(b, g, r, v, diff));
  }
  [[nodiscard]] hal::Status validate(std::string_view name) const;
};

}  // namespace swarmloc::vision
