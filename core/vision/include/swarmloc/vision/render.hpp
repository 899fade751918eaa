// Synthetic camera frames with a two-colour cylindrical landmark, for the detector tests and
// the benchmark: a known landmark centre/size, clutter of similar hues, occluders and sensor
// noise, rendered into a caller-provided frame buffer in any of the uncompressed camera
// formats. (The world simulator's camera draws its 3-D room with sim::World::render, on the
// same painting primitives: paint.hpp.)
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "swarmloc/geometry/thesis_constants.hpp"
#include "swarmloc/hal/result.hpp"
#include "swarmloc/vision/image.hpp"

namespace swarmloc::vision {

// Physical landmark of the thesis units (§3.2.2, §3.3.2) and the See3CAM_130's field of view.
inline constexpr double kLandmarkDiameterM = geometry::kLandmarkDiameterMm / 1000.0;
inline constexpr double kLandmarkHeightM = geometry::kLandmarkHeightMm / 1000.0;
inline constexpr double kThesisHfovRad = geometry::kCameraHfovRad;

struct PixelSize {
  double width_px = 0;
  double height_px = 0;
};
// Apparent size of the landmark at `distance_m` for a pinhole camera whose horizontal field of
// view is `hfov_rad` over `image_width` pixels (square pixels).
[[nodiscard]] PixelSize landmark_size_px(double distance_m, double hfov_rad = kThesisHfovRad,
                                         int image_width = 1920);

struct RenderedLandmark {
  double cx = 960, cy = 540;  // the colour transition at the middle of the cylinder, px
  double width_px = 40;
  double height_px = 76;                   // both sections together
  Bgr upper = hsv_to_bgr({60, 200, 200});  // green over red (thesis Fig. 3.11)
  Bgr lower = hsv_to_bgr({0, 200, 190});
  double shading = 0.35;  // darkening towards the silhouette edges (cylinder, Lambertian)
};

struct ColourBox {
  int x = 0, y = 0, w = 0, h = 0;  // top-left corner and size, px (clipped to the frame)
  Bgr colour{};
};

struct Scene {
  int width = 1920;
  int height = 1080;
  Bgr background{110, 115, 120};
  double background_texture = 18;  // amplitude of a low-saturation grey pattern
  std::vector<ColourBox> clutter;  // drawn behind the landmark
  std::optional<RenderedLandmark> landmark;
  std::vector<ColourBox> occluders;  // drawn in front of the landmark
  double noise_sigma = 0;            // Gaussian sensor noise per channel, 8-bit units
  std::uint64_t seed = 1;
};

// Bytes one frame of `scene` needs in `format` with a tight stride.
[[nodiscard]] std::size_t frame_bytes(const Scene& scene, PixelFormat format);
[[nodiscard]] int frame_stride(const Scene& scene, PixelFormat format);

// Renders `scene` into `out` (BGR24, YUYV or UYVY, rows `stride` bytes apart; stride 0 =
// tight). Returns the view of what was written.
hal::Result<ImageView> render_scene(const Scene& scene, PixelFormat format,
                                    std::span<std::uint8_t> out, int stride = 0);

// A frame buffer with its scene, for tests and the simulator.
struct RenderedFrame {
  std::vector<std::uint8_t> bytes;
  PixelFormat format = PixelFormat::bgr24;
  int width = 0, height = 0, stride = 0;
  [[nodiscard]] ImageView view() const {
    return ImageView{bytes.data(), format, width, height, stride};
  }
};
hal::Result<RenderedFrame> render_frame(const Scene& scene, PixelFormat format);

}  // namespace swarmloc::vision
