#include "swarmloc/vision/image.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "swarmloc/vision/paint.hpp"

namespace swarmloc::vision {

int bytes_per_pixel(PixelFormat f) noexcept {
  switch (f) {
    case PixelFormat::bgr24:
      return 3;
    case PixelFormat::yuyv:
    case PixelFormat::uyvy:
      return 2;
    case PixelFormat::gray8:
      return 1;
    case PixelFormat::mjpeg:
      return 0;
  }
  return 0;
}

hal::Status ImageView::validate(std::size_t size_bytes) const {
  const int bpp = bytes_per_pixel(format);
  if (bpp == 0)
    return hal::make_error(hal::ErrorKind::unsupported,
                           std::string("image format ") + std::string(hal::to_string(format)) +
                               " is compressed; decode it to BGR first");
  if (data == nullptr || width <= 0 || height <= 0)
    return hal::make_error(
        hal::ErrorKind::invalid_argument,
        "image is empty (" + std::to_string(width) + "x" + std::to_string(height) + ")");
  if ((format == PixelFormat::yuyv || format == PixelFormat::uyvy) && (width % 2) != 0)
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           "YUV 4:2:2 image width must be even, got " + std::to_string(width));
  if (stride < width * bpp)
    return hal::make_error(
        hal::ErrorKind::invalid_argument,
        "image stride " + std::to_string(stride) + " < width*" + std::to_string(bpp));
  const std::size_t need = static_cast<std::size_t>(stride) * static_cast<std::size_t>(height - 1) +
                           static_cast<std::size_t>(width * bpp);
  if (size_bytes < need)
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           "image buffer holds " + std::to_string(size_bytes) + " bytes, " +
                               std::to_string(need) + " needed");
  return {};
}

hal::Result<ImageView> view_of(const hal::FrameView& frame) {
  ImageView v;
  v.data = frame.data.data();
  v.format = frame.format;
  v.width = static_cast<int>(frame.width);
  v.height = static_cast<int>(frame.height);
  v.stride =
      frame.stride != 0 ? static_cast<int>(frame.stride) : v.width * bytes_per_pixel(frame.format);
  SWARMLOC_TRY(v.validate(frame.data.size()));
  return v;
}

Bgr hsv_to_bgr(Hsv c) noexcept {
  const BgrF f = hsv_to_bgr(c.h % 180, c.s, c.v);
  return Bgr{sat8(f.b), sat8(f.g), sat8(f.r)};
}

Yuv bgr_to_yuv(Bgr c) noexcept {
  // BT.601 limited range (Y 16..235, C 16..240), the inverse of yuv_to_bgr.
  const double r = c.r, g = c.g, b = c.b;
  const double y = 16 + 0.256788 * r + 0.504129 * g + 0.097906 * b;
  const double u = 128 - 0.148223 * r - 0.290993 * g + 0.439216 * b;
  const double v = 128 + 0.439216 * r - 0.367788 * g - 0.071427 * b;
  return Yuv{sat8(y), sat8(u), sat8(v)};
}

hal::Status HsvRange::validate(std::string_view name) const {
  const std::string n(name);
  if (h_min > 179 || h_max > 179)
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           n + ".hue: values must be in [0, 179] (OpenCV hue), got [" +
                               std::to_string(h_min) + ", " + std::to_string(h_max) + "]");
  if (s_min > s_max)
    return hal::make_error(
        hal::ErrorKind::invalid_argument,
        n + ".saturation: min " + std::to_string(s_min) + " > max " + std::to_string(s_max));
  if (v_min > v_max)
    return hal::make_error(
        hal::ErrorKind::invalid_argument,
        n + ".value: min " + std::to_string(v_min) + " > max " + std::to_string(v_max));
  return {};
}

}  // namespace swarmloc::vision
