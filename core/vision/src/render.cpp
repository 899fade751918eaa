#include "swarmloc/vision/render.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "swarmloc/vision/paint.hpp"
#include "swarmloc/vision/random.hpp"

namespace swarmloc::vision {

namespace {
Bgr scale(Bgr c, double f) {
  return Bgr{sat8(c.b * f), sat8(c.g * f), sat8(c.r * f)};
}

void fill_box(std::vector<Bgr>& row, int y, const ColourBox& b) {
  if (y < b.y || y >= b.y + b.h) return;
  const int w = static_cast<int>(row.size());
  for (int x = std::max(0, b.x); x < std::min(w, b.x + b.w); ++x)
    row[static_cast<std::size_t>(x)] = b.colour;
}
}  // namespace

PixelSize landmark_size_px(double distance_m, double hfov_rad, int image_width) {
  const double f = (image_width / 2.0) / std::tan(hfov_rad / 2.0);  // focal length, px
  return PixelSize{f * kLandmarkDiameterM / distance_m, f * kLandmarkHeightM / distance_m};
}

int frame_stride(const Scene& scene, PixelFormat format) {
  return scene.width * bytes_per_pixel(format);
}

std::size_t frame_bytes(const Scene& scene, PixelFormat format) {
  return static_cast<std::size_t>(frame_stride(scene, format)) *
         static_cast<std::size_t>(std::max(scene.height, 0));
}

hal::Result<ImageView> render_scene(const Scene& scene, PixelFormat format,
                                    std::span<std::uint8_t> out, int stride) {
  if (format != PixelFormat::bgr24 && format != PixelFormat::yuyv && format != PixelFormat::uyvy)
    return hal::make_error(hal::ErrorKind::unsupported,
                           "render_scene: cannot render " + std::string(hal::to_string(format)));
  ImageView view{out.data(), format, scene.width, scene.height,
                 stride != 0 ? stride : frame_stride(scene, format)};
  SWARMLOC_TRY(view.validate(out.size()));

  Rng rng(scene.seed);
  std::vector<Bgr> row(static_cast<std::size_t>(scene.width));
  // A grey, separable texture: intensity edges everywhere but (almost) no saturation.
  std::vector<double> tex_x(static_cast<std::size_t>(scene.width));
  for (int x = 0; x < scene.width; ++x)
    tex_x[static_cast<std::size_t>(x)] = std::sin(x * 0.021 + 1.3 * std::sin(x * 0.0043));
  for (int y = 0; y < scene.height; ++y) {
    const double tex_y = scene.background_texture * std::cos(y * 0.017 - 0.7 * std::sin(y * 0.006));
    for (int x = 0; x < scene.width; ++x) {
      const double g = tex_y * tex_x[static_cast<std::size_t>(x)];
      row[static_cast<std::size_t>(x)] = Bgr{
          sat8(scene.background.b + g), sat8(scene.background.g + g), sat8(scene.background.r + g)};
    }
    for (const auto& b : scene.clutter) fill_box(row, y, b);
    if (scene.landmark) {
      const RenderedLandmark& l = *scene.landmark;
      const double top = l.cy - l.height_px / 2, bottom = l.cy + l.height_px / 2;
      const double yc = y + 0.5;  // pixel centre
      if (yc >= top && yc < bottom) {
        const Bgr base = yc < l.cy ? l.upper : l.lower;
        const double half = l.width_px / 2;
        const int xa = std::max(0, static_cast<int>(std::floor(l.cx - half)));
        const int xb = std::min(scene.width - 1, static_cast<int>(std::ceil(l.cx + half)));
        for (int x = xa; x <= xb; ++x) {
          const double u = (x - l.cx) / half;  // pixel centre x is at x (see Detection)
          if (std::abs(u) > 1.0) continue;
          row[static_cast<std::size_t>(x)] = scale(base, cylinder_shade(u, l.shading));
        }
      }
    }
    for (const auto& b : scene.occluders) fill_box(row, y, b);
    if (scene.noise_sigma > 0) {
      const auto s = static_cast<float>(scene.noise_sigma);
      for (auto& c : row)
        c = Bgr{sat8(c.b + s * rng.normal()), sat8(c.g + s * rng.normal()),
                sat8(c.r + s * rng.normal())};
    }

    std::uint8_t* dst = out.data() + static_cast<std::ptrdiff_t>(y) * view.stride;
    if (format == PixelFormat::bgr24) {
      for (const auto& c : row) {
        *dst++ = c.b;
        *dst++ = c.g;
        *dst++ = c.r;
      }
      continue;
    }
    for (int x = 0; x + 1 < scene.width; x += 2) {  // 4:2:2: average chroma of the pair
      const Yuv a = bgr_to_yuv(row[static_cast<std::size_t>(x)]);
      const Yuv b = bgr_to_yuv(row[static_cast<std::size_t>(x) + 1]);
      const auto u = static_cast<std::uint8_t>((a.u + b.u + 1) / 2);
      const auto v = static_cast<std::uint8_t>((a.v + b.v + 1) / 2);
      if (format == PixelFormat::yuyv) {
        dst[0] = a.y;
        dst[1] = u;
        dst[2] = b.y;
        dst[3] = v;
      } else {
        dst[0] = u;
        dst[1] = a.y;
        dst[2] = v;
        dst[3] = b.y;
      }
      dst += 4;
    }
  }
  return view;
}

hal::Result<RenderedFrame> render_frame(const Scene& scene, PixelFormat format) {
  RenderedFrame f;
  f.bytes.resize(frame_bytes(scene, format));
  SWARMLOC_TRY_ASSIGN(auto v, render_scene(scene, format, f.bytes));
  f.format = format;
  f.width = scene.width;
  f.height = scene.height;
  f.stride = v.stride;
  return f;
}

}  // namespace swarmloc::vision
