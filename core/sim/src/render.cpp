// Camera twin: a pinhole view (60.2° HFOV, 1920x1080) of the landmarks as flat-shaded
// cylinders with their two colour sections, nearest drawn last (occlusion), over a wall /
// floor background with the floor's 304.8 mm tile lines, with pixel noise. Only each
// cylinder's screen rectangle and the pixels the tile lines cross are drawn, so a frame costs
// a few milliseconds.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "swarmloc/sim/world.hpp"

namespace swarmloc::sim {
namespace {

struct Bgr {
  double b, g, r;
};

// OpenCV HSV (h 0..179) to BGR 0..255.
Bgr hsv_to_bgr(Hsv c, double value_scale = 1.0) {
  const double h = c.h * 2.0, s = c.s / 255.0, v = std::clamp(c.v * value_scale, 0.0, 255.0);
  const double cc = v * s;
  const double hp = std::fmod(h / 60.0, 6.0);
  const double x = cc * (1 - std::abs(std::fmod(hp, 2.0) - 1));
  double r = 0, g = 0, b = 0;
  if (hp < 1) { r = cc; g = x; }
  else if (hp < 2) { r = x; g = cc; }
  else if (hp < 3) { g = cc; b = x; }
  else if (hp < 4) { g = x; b = cc; }
  else if (hp < 5) { r = x; b = cc; }
  else { r = cc; b = x; }
  const double m = v - cc;
  return {b + m, g + m, r + m};
}

// The thesis lab's floor: 304.8 mm (1 ft) tiles (§5.1.1 places the landmark on their grid),
// their joints a few millimetres of slightly darker grout. Only the value drops, hue and the
// floor's low saturation stay, so no line can pass for a landmark's saturated colour.
constexpr double kGroutMm = 3.0;
constexpr double kGroutDarkening = 0.25;  // at full pixel coverage
// Rows whose footprint makes the grout cover less than this of a pixel are left plain: the
// lines fade into the floor towards the horizon instead of aliasing into moiré.
constexpr double kMinCoverage = 0.02;

std::uint8_t u8(double v) { return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L)); }

// BT.601 limited range, what OpenCV's COLOR_YUV2BGR_UYVY inverts.
std::array<std::uint8_t, 3> to_yuv(Bgr c) {
  return {u8(16 + 0.257 * c.r + 0.504 * c.g + 0.098 * c.b), u8(128 - 0.148 * c.r - 0.291 * c.g + 0.439 * c.b),
          u8(128 + 0.439 * c.r - 0.368 * c.g - 0.071 * c.b)};
}

void put_pixel(std::uint8_t* row, std::uint32_t u, hal::PixelFormat f, Bgr c) {
  if (f == hal::PixelFormat::bgr24) {
    std::uint8_t* p = row + 3 * u;
    p[0] = u8(c.b);
    p[1] = u8(c.g);
    p[2] = u8(c.r);
  } else {  // uyvy: U0 Y0 V0 Y1 per pixel pair; chroma written by the even pixel
    const auto yuv = to_yuv(c);
    std::uint8_t* p = row + 2 * (u & ~1u);
    if ((u & 1u) == 0) {
      p[0] = yuv[1];
      p[1] = yuv[0];
      p[2] = yuv[2];
    } else {
      p[3] = yuv[0];
    }
  }
}

}  // namespace

hal::Status World::render(std::string_view id, double head_angle_rad, std::span<std::uint8_t> buffer,
                          hal::PixelFormat format, std::uint32_t stride, std::mt19937_64& rng) const {
  using hal::ErrorKind;
  const std::uint32_t W = camera_.width, H = camera_.height;
  std::uint32_t bpp = 0;
  if (format == hal::PixelFormat::uyvy) bpp = 2;
  else if (format == hal::PixelFormat::bgr24) bpp = 3;
  else
    return hal::make_error(ErrorKind::unsupported,
                           fmt::format("render: pixel format {} unsupported (uyvy, bgr24)", hal::to_string(format)));
  if (stride < W * bpp)
    return hal::make_error(ErrorKind::invalid_argument, fmt::format("render: stride {} < {} bytes per row", stride, W * bpp));
  if (buffer.size() < static_cast<std::size_t>(stride) * H)
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("render: buffer of {} bytes, {}x{} needs {}", buffer.size(), W, H,
                                       static_cast<std::size_t>(stride) * H));
  auto pose = unit_pose(id);
  if (!pose) return std::move(pose).error();

  // Background: wall above the horizon, floor below (camera optical axis is horizontal).
  std::vector<std::uint8_t> wall_row(W * bpp), floor_row(W * bpp);
  for (std::uint32_t u = 0; u < W; ++u) {
    put_pixel(wall_row.data(), u, format, hsv_to_bgr(room_.wall));
    put_pixel(floor_row.data(), u, format, hsv_to_bgr(room_.floor));
  }
  const double f = camera_.focal_px(), cx = 0.5 * W, cy = 0.5 * H;
  for (std::uint32_t v = 0; v < H; ++v)
    std::memcpy(buffer.data() + static_cast<std::size_t>(v) * stride, (v < cy ? wall_row : floor_row).data(), W * bpp);

  const double a = pose->phi_rad + head_angle_rad;
  const double ca = std::cos(a), sa = std::sin(a);

  // Floor tile lines x = k·T and y = k·T. Row v (pixel centre) sees the floor at forward
  // distance Z = f·h / (v + ½ − cy) (h: optical centre above the floor); along the row the
  // floor point moves by −(Z/f)·left per pixel, and from row to row by dZ/dv·(fwd + x_n·left).
  // A line covers a pixel by the grout width over the pixel's footprint across it, which
  // fades the far lines instead of aliasing them.
  const Bgr floor_bgr = hsv_to_bgr(room_.floor);
  const double dir_fwd[2] = {ca, sa}, dir_left[2] = {-sa, ca}, cam[2] = {pose->x_mm, pose->y_mm};
  for (std::uint32_t v = static_cast<std::uint32_t>(std::ceil(cy)); v < H; ++v) {
    const double dv = v + 0.5 - cy;
    if (dv <= 0) continue;
    const double z = f * camera_.height_mm / dv, dz_dv = z / dv;
    std::uint8_t* row = buffer.data() + static_cast<std::size_t>(v) * stride;
    for (int axis = 0; axis < 2; ++axis) {
      const double p0 = cam[axis] + z * dir_fwd[axis] + z * (cx - 0.5) / f * dir_left[axis];  // at u = 0
      const double g = -z / f * dir_left[axis];                                           // per pixel
      const double span_lo = std::min(p0, p0 + g * W), span_hi = std::max(p0, p0 + g * W);
      // The row's footprint across the line, at its smallest (image centre) and largest (edge).
      const double foot_min = dz_dv * std::abs(dir_fwd[axis]);
      const double foot_max = dz_dv * (std::abs(dir_fwd[axis]) + 0.5 * W / f * std::abs(dir_left[axis]));
      if (kGroutMm / (std::abs(g) + foot_min) < kMinCoverage) continue;
      const auto k0 = static_cast<long>(std::ceil((span_lo - foot_max) / kTileMm));
      const auto k1 = static_cast<long>(std::floor((span_hi + foot_max) / kTileMm));
      if (k1 - k0 > static_cast<long>(W)) continue;  // sub-pixel tiles: nothing to draw
      for (long k = k0; k <= k1; ++k) {
        const double line = static_cast<double>(k) * kTileMm;
        double u_lo = 0, u_hi = W, foot = foot_max;
        if (std::abs(g) > 1e-12) {
          const double u_star = (line - p0) / g;
          foot = dz_dv * std::abs(dir_fwd[axis] + (cx - 0.5 - u_star) / f * dir_left[axis]);
          const double half = std::max(0.5, 0.5 * (kGroutMm + foot) / std::abs(g));
          u_lo = u_star - half;
          u_hi = u_star + half;
        } else if (std::abs(p0 - line) > 0.5 * (kGroutMm + foot)) {
          continue;
        }
        const double coverage = kGroutMm / (std::abs(g) + foot);
        if (coverage < kMinCoverage) continue;
        const double shade = 1.0 - kGroutDarkening * std::min(1.0, coverage);
        const Bgr grout{floor_bgr.b * shade, floor_bgr.g * shade, floor_bgr.r * shade};
        const long first = std::max(0L, std::lround(u_lo)), last = std::min(static_cast<long>(W) - 1, std::lround(u_hi) - 1);
        for (long u = first; u <= last; ++u) put_pixel(row, static_cast<std::uint32_t>(u), format, grout);
      }
    }
  }

  // Cylinders, far to near so nearer ones cover farther ones.
  struct Item {
    double fwd, left;
    const LandmarkLook* look;
  };
  std::vector<Item> items;
  for (const auto& c : cylinders_except(id)) {
    const double dx = c.c.x() - pose->x_mm, dy = c.c.y() - pose->y_mm;
    const double fwd = ca * dx + sa * dy, left = -sa * dx + ca * dy;
    if (fwd > c.look->radius_mm + 50.0) items.push_back({fwd, left, c.look});
  }
  std::sort(items.begin(), items.end(), [](const Item& x, const Item& y) { return x.fwd > y.fwd; });
  for (const Item& it : items) {
    const double uc = cx - f * it.left / it.fwd;
    const double half = f * it.look->radius_mm / it.fwd;
    const double v_top = cy - f * (it.look->height_mm - camera_.height_mm) / it.fwd;
    const double v_mid = cy - f * (0.5 * it.look->height_mm - camera_.height_mm) / it.fwd;
    const double v_bot = cy + f * camera_.height_mm / it.fwd;
    const long u0 = std::max(0L, std::lround(uc - half)), u1 = std::min(static_cast<long>(W) - 1, std::lround(uc + half));
    const long r0 = std::max(0L, std::lround(v_top)), r1 = std::min(static_cast<long>(H) - 1, std::lround(v_bot));
    if (u0 > u1 || r0 > r1) continue;
    const long rm = std::lround(v_mid);
    for (long u = u0; u <= u1; ++u) {
      const double xn = std::clamp((static_cast<double>(u) - uc) / half, -1.0, 1.0);
      const double shade = 0.6 + 0.4 * std::sqrt(1.0 - xn * xn);  // lit from the camera side
      const Bgr top = hsv_to_bgr(it.look->top, shade), bottom = hsv_to_bgr(it.look->bottom, shade);
      for (long v = r0; v <= r1; ++v)
        put_pixel(buffer.data() + static_cast<std::size_t>(v) * stride, static_cast<std::uint32_t>(u), format,
                  v < rm ? top : bottom);
    }
  }

  // Sensor noise: one saturating add per byte from the precomputed table.
  if (camera_.noise_sigma > 0) {
    std::uniform_int_distribution<std::size_t> offset(0, (1u << 16) - 1);
    for (std::uint32_t v = 0; v < H; ++v) {
      std::uint8_t* row = buffer.data() + static_cast<std::size_t>(v) * stride;
      const std::int8_t* n = noise_.data() + offset(rng);
      for (std::uint32_t i = 0; i < W * bpp; ++i) {
        const int x = row[i] + n[i];
        row[i] = static_cast<std::uint8_t>(x < 0 ? 0 : (x > 255 ? 255 : x));
      }
    }
  }
  return {};
}

}  // namespace swarmloc::sim
