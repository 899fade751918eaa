// The synthetic-frame renderer's output, pinned: every format, a landmark with its shading,
// clutter, an occluder, the background texture and sensor noise.
#include <catch2/catch.hpp>

#include <cstdint>
#include <vector>

#include "swarmloc/vision/render.hpp"

using namespace swarmloc::vision;

namespace {
std::uint64_t checksum(const std::vector<std::uint8_t>& bytes) {  // FNV-1a
  std::uint64_t h = 1469598103934665603ULL;
  for (std::uint8_t b : bytes) h = (h ^ b) * 1099511628211ULL;
  return h;
}
Scene busy_scene(double noise_sigma) {
  Scene s;
  s.width = 640;
  s.height = 360;
  RenderedLandmark l;
  l.cx = 301.3;
  l.cy = 170.6;
  l.width_px = 37.5;
  l.height_px = 71.2;
  s.landmark = l;
  s.clutter.push_back({40, 60, 90, 50, hsv_to_bgr({4, 180, 170})});
  s.clutter.push_back({500, 200, 60, 120, hsv_to_bgr({57, 150, 190})});
  s.occluders.push_back({290, 150, 12, 40, Bgr{60, 70, 80}});
  s.noise_sigma = noise_sigma;
  s.seed = 9;
  return s;
}
}  // namespace

TEST_CASE("render_scene: frames are pixel-identical to the recorded ones in every format") {
  // Recorded from the renderer before its painting primitives were shared with the world
  // simulator's: a refactoring must not move one pixel.
  struct Case {
    double noise;
    PixelFormat format;
    std::uint64_t expected;
  };
  const Case cases[] = {
      {0.0, PixelFormat::bgr24, 0x85092e3cd7a57261ULL},
      {0.0, PixelFormat::yuyv, 0x79017d23a0ce7935ULL},
      {0.0, PixelFormat::uyvy, 0x6ae87deb24269f21ULL},
      {3.0, PixelFormat::bgr24, 0xdb7ee49e60c063c2ULL},
      {3.0, PixelFormat::uyvy, 0xd85417d41c51f8e4ULL},
  };
  for (const Case& c : cases) {
    auto f = render_frame(busy_scene(c.noise), c.format);
    REQUIRE(f.ok());
    INFO("noise " << c.noise << " format " << swarmloc::hal::to_string(c.format));
    CHECK(checksum(f->bytes) == c.expected);
  }
}
