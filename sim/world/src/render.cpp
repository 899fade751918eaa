// Camera twin: a pinhole view (60.2° HFOV, 1920x1080) of the landmarks as flat-shaded
// cylinders with their two colour sections, nearest drawn last (occlusion), over a wall /
// floor background with the floor's 304.8 mm tile lines, with pixel noise. Only each
// cylinder's screen rectangle and the pixels the tile lines cross are drawn, row by row with
// every layer while the row is in cache, so a 1080p frame costs about 0.4 ms; a pool's threads
// can share the rows. Colours and shading are vision's painting primitives (paint.hpp), which
// the detector's synthetic scenes use too.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <optional>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "swarmloc/sim/world.hpp"
#include "swarmloc/vision/paint.hpp"

namespace swarmloc::sim {
namespace {

using vision::BgrF;
using vision::sat8;

BgrF to_bgr(Hsv c, double value_scale = 1.0) {
  return vision::hsv_to_bgr(c.h, c.s, c.v, value_scale);
}

// The thesis lab's floor: 304.8 mm (1 ft) tiles (§5.1.1 places the landmark on their grid),
// their joints a few millimetres of slightly darker grout. Only the value drops, hue and the
// floor's low saturation stay, so no line can pass for a landmark's saturated colour.
constexpr double kGroutMm = 3.0;
constexpr double kGroutDarkening = 0.25;  // at full pixel coverage
// Rows whose footprint makes the grout cover less than this of a pixel are left plain: the
// lines fade into the floor towards the horizon instead of aliasing into moiré.
constexpr double kMinCoverage = 0.02;
// A landmark's flat shading: its silhouette edges at 0.6 of the brightness of its axis.
constexpr double kCylinderEdgeDarkening = 0.4;

// BT.601 limited range, what OpenCV's COLOR_YUV2BGR_UYVY inverts.
std::array<std::uint8_t, 3> to_yuv(BgrF c) {
  return {sat8(16 + 0.257 * c.r + 0.504 * c.g + 0.098 * c.b),
          sat8(128 - 0.148 * c.r - 0.291 * c.g + 0.439 * c.b),
          sat8(128 + 0.439 * c.r - 0.368 * c.g - 0.071 * c.b)};
}

// The frame being drawn and its layout (checked by frame_of).
struct Frame {
  std::span<std::uint8_t> bytes;
  hal::PixelFormat format;
  std::uint32_t stride, width, height, bpp;
  [[nodiscard]] std::uint8_t* row(std::uint32_t v) const {
    return bytes.data() + static_cast<std::size_t>(v) * stride;
  }
};

hal::Result<Frame> frame_of(std::span<std::uint8_t> buffer, hal::PixelFormat format,
                            std::uint32_t stride, std::uint32_t W, std::uint32_t H) {
  using hal::ErrorKind;
  std::uint32_t bpp = 0;
  if (format == hal::PixelFormat::uyvy)
    bpp = 2;
  else if (format == hal::PixelFormat::bgr24)
    bpp = 3;
  else
    return hal::make_error(
        ErrorKind::unsupported,
        fmt::format("render: pixel format {} unsupported (uyvy, bgr24)", hal::to_string(format)));
  if (stride < W * bpp)
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("render: stride {} < {} bytes per row", stride, W * bpp));
  if (buffer.size() < static_cast<std::size_t>(stride) * H)
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("render: buffer of {} bytes, {}x{} needs {}", buffer.size(),
                                       W, H, static_cast<std::size_t>(stride) * H));
  return Frame{buffer, format, stride, W, H, bpp};
}

// A colour in the frame's pixel format, converted once for the many pixels it paints: BGR, or
// Y, U, V.
struct Pixel {
  std::array<std::uint8_t, 3> c;
};

Pixel pixel_of(hal::PixelFormat f, BgrF c) {
  if (f == hal::PixelFormat::bgr24) return {{sat8(c.b), sat8(c.g), sat8(c.r)}};
  return {to_yuv(c)};
}

void put_pixel(std::uint8_t* row, std::uint32_t u, hal::PixelFormat f, Pixel px) {
  if (f == hal::PixelFormat::bgr24) {
    std::uint8_t* p = row + 3 * u;
    p[0] = px.c[0];
    p[1] = px.c[1];
    p[2] = px.c[2];
  } else {  // uyvy: U0 Y0 V0 Y1 per pixel pair; chroma written by the even pixel
    std::uint8_t* p = row + 2 * (u & ~1u);
    if ((u & 1u) == 0) {
      p[0] = px.c[1];
      p[1] = px.c[0];
      p[2] = px.c[2];
    } else {
      p[3] = px.c[0];
    }
  }
}

// Where the camera is and how it projects: the optical axis horizontal, at the unit's heading
// plus the head's angle.
struct View {
  double f, cx, cy;  // focal length and principal point, px
  double height_mm;  // optical centre above the floor
  double x, y;       // optical centre on the floor plan, mm
  double ca, sa;     // cos/sin of the axis' bearing
};

// Background: wall above the horizon, floor below, one template row of each.
struct Background {
  std::vector<std::uint8_t> wall, floor;
};

Background background_of(const Frame& fr, const Room& room) {
  Background bg{std::vector<std::uint8_t>(fr.width * fr.bpp),
                std::vector<std::uint8_t>(fr.width * fr.bpp)};
  const Pixel wall = pixel_of(fr.format, to_bgr(room.wall)),
              floor = pixel_of(fr.format, to_bgr(room.floor));
  for (std::uint32_t u = 0; u < fr.width; ++u) {
    put_pixel(bg.wall.data(), u, fr.format, wall);
    put_pixel(bg.floor.data(), u, fr.format, floor);
  }
  return bg;
}

// One floor row's tile lines along one axis (x = k·T or y = k·T). Row v (pixel centre) sees
// the floor at forward distance z; along the row the floor point moves by −(z/f)·left per
// pixel, and from row to row by dz/dv·(fwd + x_n·left). A line covers a pixel by the grout
// width over the pixel's footprint across it, which fades the far lines instead of aliasing
// them.
void paint_row_lines(const Frame& fr, std::uint8_t* row, const View& view, int axis, double z,
                     double dz_dv, BgrF floor_bgr) {
  const double W = fr.width, f = view.f, cx = view.cx;
  const double dir_fwd[2] = {view.ca, view.sa}, dir_left[2] = {-view.sa, view.ca},
               cam[2] = {view.x, view.y};
  const double p0 =
      cam[axis] + z * dir_fwd[axis] + z * (cx - 0.5) / f * dir_left[axis];  // at u = 0
  const double g = -z / f * dir_left[axis];                                 // per pixel
  const double span_lo = std::min(p0, p0 + g * W), span_hi = std::max(p0, p0 + g * W);
  // The row's footprint across the line, at its smallest (image centre) and largest (edge).
  const double foot_min = dz_dv * std::abs(dir_fwd[axis]);
  const double foot_max =
      dz_dv * (std::abs(dir_fwd[axis]) + 0.5 * W / f * std::abs(dir_left[axis]));
  if (kGroutMm / (std::abs(g) + foot_min) < kMinCoverage) return;
  const auto k0 = static_cast<long>(std::ceil((span_lo - foot_max) / kTileMm));
  const auto k1 = static_cast<long>(std::floor((span_hi + foot_max) / kTileMm));
  if (k1 - k0 > static_cast<long>(fr.width)) return;  // sub-pixel tiles: nothing to draw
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
    const Pixel grout =
        pixel_of(fr.format, {floor_bgr.b * shade, floor_bgr.g * shade, floor_bgr.r * shade});
    const long first = std::max(0L, std::lround(u_lo)),
               last = std::min(static_cast<long>(fr.width) - 1, std::lround(u_hi) - 1);
    for (long u = first; u <= last; ++u)
      put_pixel(row, static_cast<std::uint32_t>(u), fr.format, grout);
  }
}

// Floor tile lines on one row below the horizon: row v sees the floor at
// z = f·h / (v + ½ − cy).
void paint_floor_lines(const Frame& fr, std::uint32_t v, const View& view, BgrF floor_bgr) {
  const double dv = v + 0.5 - view.cy;
  if (v < static_cast<std::uint32_t>(std::ceil(view.cy)) || dv <= 0) return;
  const double z = view.f * view.height_mm / dv, dz_dv = z / dv;
  for (int axis = 0; axis < 2; ++axis)
    paint_row_lines(fr, fr.row(v), view, axis, z, dz_dv, floor_bgr);
}

// A landmark in camera coordinates: forward and to the left of the optical centre, mm.
struct Item {
  double fwd, left;
  const LandmarkLook* look;
};

// A landmark's screen rectangle (columns u0..u1, rows r0..r1, the top colour above row rm) and
// its flat-shaded colours, column by column.
struct ScreenCylinder {
  long u0, u1, r0, r1, rm;
  std::vector<Pixel> top, bottom;  // [u − u0]
};

std::optional<ScreenCylinder> cylinder_of(const Frame& fr, const View& view, const Item& it) {
  const double f = view.f, cx = view.cx, cy = view.cy, h = view.height_mm;
  const double uc = cx - f * it.left / it.fwd;
  const double half = f * it.look->radius_mm / it.fwd;
  const double v_top = cy - f * (it.look->height_mm - h) / it.fwd;
  const double v_mid = cy - f * (0.5 * it.look->height_mm - h) / it.fwd;
  const double v_bot = cy + f * h / it.fwd;
  const long W = fr.width, H = fr.height;
  ScreenCylinder c{std::max(0L, std::lround(uc - half)),
                   std::min(W - 1, std::lround(uc + half)),
                   std::max(0L, std::lround(v_top)),
                   std::min(H - 1, std::lround(v_bot)),
                   std::lround(v_mid),
                   {},
                   {}};
  if (c.u0 > c.u1 || c.r0 > c.r1) return std::nullopt;
  for (long u = c.u0; u <= c.u1; ++u) {
    const double xn = std::clamp((static_cast<double>(u) - uc) / half, -1.0, 1.0);
    const double shade = vision::cylinder_shade(xn, kCylinderEdgeDarkening);
    c.top.push_back(pixel_of(fr.format, to_bgr(it.look->top, shade)));
    c.bottom.push_back(pixel_of(fr.format, to_bgr(it.look->bottom, shade)));
  }
  return c;
}

void paint_cylinder(const Frame& fr, std::uint32_t v, const ScreenCylinder& c) {
  const long row = v;
  if (row < c.r0 || row > c.r1) return;
  const std::vector<Pixel>& colours = row < c.rm ? c.top : c.bottom;
  std::uint8_t* p = fr.row(v);
  for (long u = c.u0; u <= c.u1; ++u)
    put_pixel(p, static_cast<std::uint32_t>(u), fr.format, colours[u - c.u0]);
}

// Everything a row is painted from.
struct Layers {
  const Frame& frame;
  const View& view;
  const Background& bg;
  BgrF floor;
  const std::vector<ScreenCylinder>& cylinders;
  const std::vector<std::size_t>& noise_offsets;  // per row; empty: no noise
  const std::vector<std::int8_t>& noise;
};

void paint_rows(const Layers& l, std::uint32_t first, std::uint32_t end) {
  const Frame fr = l.frame;
  const std::size_t row_bytes = std::size_t{fr.width} * fr.bpp;
  for (std::uint32_t v = first; v < end; ++v) {
    std::memcpy(fr.row(v), (v < l.view.cy ? l.bg.wall : l.bg.floor).data(), row_bytes);
    paint_floor_lines(fr, v, l.view, l.floor);
    for (const ScreenCylinder& c : l.cylinders) paint_cylinder(fr, v, c);
    if (!l.noise_offsets.empty())
      add_noise_row(fr.row(v), l.noise.data() + l.noise_offsets[v], row_bytes);
  }
}

}  // namespace

void add_noise_row(std::uint8_t* row, const std::int8_t* noise, std::size_t n) noexcept {
  std::size_t i = 0;
#if defined(__SSE2__)
  // Both moved to signed bytes (x − 128 by flipping the top bit), one saturating signed add
  // clamps to [−128, 127], and flipping back is the clamp to [0, 255] of the scalar loop.
  const __m128i bias = _mm_set1_epi8(static_cast<char>(0x80));
  for (; i + 16 <= n; i += 16) {
    auto* p = reinterpret_cast<__m128i*>(row + i);
    const __m128i x = _mm_xor_si128(_mm_loadu_si128(p), bias);
    const __m128i d = _mm_loadu_si128(reinterpret_cast<const __m128i*>(noise + i));
    _mm_storeu_si128(p, _mm_xor_si128(_mm_adds_epi8(x, d), bias));
  }
#endif
  for (; i < n; ++i) {
    const int x = row[i] + noise[i];
    row[i] = static_cast<std::uint8_t>(x < 0 ? 0 : (x > 255 ? 255 : x));
  }
}

hal::Status World::render(std::string_view id, double head_angle_rad,
                          std::span<std::uint8_t> buffer, hal::PixelFormat format,
                          std::uint32_t stride, std::mt19937_64& rng, parallel::Pool* pool) const {
  SWARMLOC_TRY_ASSIGN(auto frame, frame_of(buffer, format, stride, camera_.width, camera_.height));
  SWARMLOC_TRY_ASSIGN(const auto pose, unit_pose(id));
  const double a = pose.phi_rad + head_angle_rad;
  const View view{camera_.focal_px(), 0.5 * camera_.width, 0.5 * camera_.height, camera_.height_mm,
                  pose.x_mm,          pose.y_mm,           std::cos(a),          std::sin(a)};

  // Cylinders, far to near so nearer ones cover farther ones.
  std::vector<Item> items;
  for (const auto& c : cylinders_except(id)) {
    const double dx = c.c.x() - pose.x_mm, dy = c.c.y() - pose.y_mm;
    const double fwd = view.ca * dx + view.sa * dy, left = -view.sa * dx + view.ca * dy;
    if (fwd > c.look->radius_mm + 50.0) items.push_back({fwd, left, c.look});
  }
  std::sort(items.begin(), items.end(), [](const Item& x, const Item& y) { return x.fwd > y.fwd; });
  std::vector<ScreenCylinder> cylinders;
  for (const Item& it : items)
    if (auto c = cylinder_of(frame, view, it)) cylinders.push_back(std::move(*c));
  // Row by row, every layer while the row is in cache: background, tile lines, cylinders, then
  // the sensor noise (one saturating add per byte from the precomputed table, at a random
  // offset per row, all drawn first so that the rows can be painted in any order).
  const Background bg = background_of(frame, room_);
  const BgrF floor_bgr = to_bgr(room_.floor);
  std::vector<std::size_t> offsets;
  if (camera_.noise_sigma > 0) {
    std::uniform_int_distribution<std::size_t> offset(0, (1u << 16) - 1);
    offsets.resize(frame.height);
    for (auto& o : offsets) o = offset(rng);
  }
  const Layers layers{frame, view, bg, floor_bgr, cylinders, offsets, noise_};
  parallel::for_each(pool, frame.height, [&layers](std::size_t first, std::size_t end) {
    paint_rows(layers, static_cast<std::uint32_t>(first), static_cast<std::uint32_t>(end));
  });
  return {};
}

}  // namespace swarmloc::sim
