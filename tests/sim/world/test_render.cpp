#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <vector>

#include "swarmloc/sim/world.hpp"

using namespace swarmloc::sim;
using swarmloc::hal::PixelFormat;

namespace {
World scene() {
  CameraModel cam;
  cam.noise_sigma = 2.0;
  World w(Room{}, cam);
  UnitSpec s1;
  s1.id = "S1";
  REQUIRE(w.add_unit(s1).ok());
  LandmarkSpec near;
  near.id = "NEAR";
  near.position = {2000, 0};
  near.look.top = *colour_by_name("green");
  near.look.bottom = *colour_by_name("magenta");
  LandmarkSpec far;
  far.id = "FAR";
  far.position = {4000, 30};
  far.look.top = *colour_by_name("red");
  far.look.bottom = *colour_by_name("blue");
  LandmarkSpec side;
  side.id = "SIDE";
  side.position = {3000, -600};
  side.look.top = *colour_by_name("red");
  side.look.bottom = *colour_by_name("blue");
  REQUIRE(w.add_landmark(near).ok());
  REQUIRE(w.add_landmark(far).ok());
  REQUIRE(w.add_landmark(side).ok());
  return w;
}

// Hue distance on OpenCV's 0..179 circle (red sits at both ends).
int hue_diff(int a, int b) {
  const int d = std::abs(a - b) % 180;
  return std::min(d, 180 - d);
}

cv::Vec3b hsv_at(const cv::Mat& bgr, int u, int v) {
  cv::Mat px = bgr(cv::Rect(u, v, 1, 1)).clone(), hsv;
  cv::cvtColor(px, hsv, cv::COLOR_BGR2HSV);
  return hsv.at<cv::Vec3b>(0, 0);
}
}  // namespace

TEST_CASE("render: landmarks appear where the pinhole model puts them, with both colour sections") {
  World w = scene();
  std::vector<std::uint8_t> buf(1920 * 1080 * 3);
  std::mt19937_64 rng(1);
  REQUIRE(w.render("S1", 0.0, buf, PixelFormat::bgr24, 1920 * 3, rng).ok());
  cv::Mat img(1080, 1920, CV_8UC3, buf.data());
  const double f = w.camera().focal_px();
  CHECK(f == Approx(960 / std::tan(30.1 * std::numbers::pi / 180)));
  // SIDE is to the right (negative y = right of the camera).
  const double u_side = *w.project_u("S1", 0.0, {3000, -600});
  CHECK(u_side == Approx(960 + f * 600 / 3000));
  const int us = static_cast<int>(u_side);
  const int top_row = static_cast<int>(540 - f * 50 / 3000.0),
            bottom_row = static_cast<int>(540 + f * 50 / 3000.0);
  CHECK(hue_diff(hsv_at(img, us, top_row)[0], 0) <= 4);       // red top
  CHECK(hue_diff(hsv_at(img, us, bottom_row)[0], 118) <= 4);  // blue bottom
  // Background above the horizon is the wall, not a landmark colour.
  CHECK(hsv_at(img, 100, 100)[1] < 80);
}

TEST_CASE("render: the nearer landmark occludes the farther one") {
  World w = scene();
  std::vector<std::uint8_t> buf(1920 * 1080 * 3);
  std::mt19937_64 rng(2);
  REQUIRE(w.render("S1", 0.0, buf, PixelFormat::bgr24, 1920 * 3, rng).ok());
  cv::Mat img(1080, 1920, CV_8UC3, buf.data());
  const int u = static_cast<int>(*w.project_u("S1", 0.0, {4000, 30}));
  const int row = static_cast<int>(540 - w.camera().focal_px() * 50 / 4000.0);
  CHECK(hue_diff(hsv_at(img, u, row)[0], 60) <= 4);  // NEAR's green, not FAR's red
}

TEST_CASE("render: turning the head moves the landmark the other way in the image") {
  World w = scene();
  const double u0 = *w.project_u("S1", 0.0, {3000, -600});
  const double u1 = *w.project_u("S1", -0.1, {3000, -600});
  CHECK(u1 < u0);
  CHECK_FALSE(w.project_u("S1", std::numbers::pi, {3000, -600}).has_value());
}

TEST_CASE("render: UYVY output decodes (BT.601) to the same colours as the BGR output") {
  World w = scene();
  std::vector<std::uint8_t> bgr(1920 * 1080 * 3), uyvy(1920 * 1080 * 2);
  std::mt19937_64 rng(3);
  REQUIRE(w.render("S1", 0.0, bgr, PixelFormat::bgr24, 1920 * 3, rng).ok());
  REQUIRE(w.render("S1", 0.0, uyvy, PixelFormat::uyvy, 1920 * 2, rng).ok());
  cv::Mat decoded;
  cv::cvtColor(cv::Mat(1080, 1920, CV_8UC2, uyvy.data()), decoded, cv::COLOR_YUV2BGR_UYVY);
  cv::Mat ref(1080, 1920, CV_8UC3, bgr.data());
  const int u = static_cast<int>(*w.project_u("S1", 0.0, {3000, -600})) & ~1;
  const int row = static_cast<int>(540 - w.camera().focal_px() * 50 / 3000.0);
  CHECK(hue_diff(hsv_at(decoded, u, row)[0], hsv_at(ref, u, row)[0]) <= 4);
  CHECK(std::abs(hsv_at(decoded, 100, 900)[2] - hsv_at(ref, 100, 900)[2]) <= 16);
}

TEST_CASE("render: a too-small buffer, short stride or unsupported format is refused") {
  World w = scene();
  std::mt19937_64 rng(4);
  std::vector<std::uint8_t> small(100);
  CHECK_THAT(w.render("S1", 0, small, PixelFormat::bgr24, 1920 * 3, rng).error().message,
             Catch::Contains("buffer"));
  std::vector<std::uint8_t> buf(1920 * 1080 * 3);
  CHECK_THAT(w.render("S1", 0, buf, PixelFormat::bgr24, 100, rng).error().message,
             Catch::Contains("stride"));
  CHECK_THAT(w.render("S1", 0, buf, PixelFormat::mjpeg, 1920 * 3, rng).error().message,
             Catch::Contains("unsupported"));
}

TEST_CASE(
    "render: the floor shows the 304.8 mm tile lines below the horizon, darker but no landmark "
    "colour") {
  CameraModel cam;
  cam.noise_sigma = 0.0;
  World w(Room{}, cam);
  UnitSpec s1;
  s1.id = "S1";  // at the origin, looking along +x
  REQUIRE(w.add_unit(s1).ok());
  std::vector<std::uint8_t> buf(1920 * 1080 * 3);
  std::mt19937_64 rng(3);
  REQUIRE(w.render("S1", 0.0, buf, PixelFormat::bgr24, 1920 * 3, rng).ok());
  cv::Mat img(1080, 1920, CV_8UC3, buf.data());
  const double f = w.camera().focal_px(), h = w.camera().height_mm;
  auto value = [&](int u, int v) { return static_cast<int>(hsv_at(img, u, v)[2]); };
  const int plain = value(700, 1000);  // floor between the lines
  // The line x = 2·304.8 runs across the view: a row band at v = cy + f·h / 609.6.
  const int v_line = static_cast<int>(540 + f * h / (2 * kTileMm) - 0.5);
  CHECK(value(1200, v_line) < plain - 15);
  CHECK(value(1200, v_line + 8) == plain);
  CHECK(value(1200, v_line - 8) == plain);
  // The line y = +304.8 (left of the camera) recedes towards the vanishing point:
  // u = cx − (T/h)·(v + ½ − cy) − ½ on every floor row.
  for (int v : {700, 800, 1000}) {
    INFO(v);
    const int u_line = static_cast<int>(std::lround(960 - kTileMm / h * (v + 0.5 - 540) - 0.5));
    if (u_line < 20) continue;
    CHECK(value(u_line, v) < plain - 15);
    CHECK(value(u_line + 15, v) == plain);
    CHECK(value(u_line - 15, v) == plain);
  }
  // Far lines fade instead of aliasing; the wall above the horizon has none.
  CHECK(value(1200, 545) >= plain - 6);
  for (int u = 0; u < 1920; u += 7) REQUIRE(value(u, 300) == value(0, 300));
  // Grout keeps the floor's hue and low saturation: no landmark colour box (saturation ≥ 60)
  // can take it.
  cv::Mat hsv;
  cv::cvtColor(img(cv::Rect(0, 541, 1920, 539)), hsv, cv::COLOR_BGR2HSV);
  std::vector<cv::Mat> channels;
  cv::split(hsv, channels);
  double max_sat = 0;
  cv::minMaxLoc(channels[1], nullptr, &max_sat);
  CHECK(max_sat < 60);
}

namespace {
// FNV-1a over every byte of a frame.
std::uint64_t checksum(const std::vector<std::uint8_t>& bytes) {
  std::uint64_t h = 1469598103934665603ULL;
  for (std::uint8_t b : bytes) h = (h ^ b) * 1099511628211ULL;
  return h;
}
}  // namespace

TEST_CASE(
    "render: frames are pixel-identical to the recorded ones (tiles, occlusion, shading, noise, "
    "both formats)") {
  // Recorded from the renderer before its painting primitives were shared with
  // vision::render_scene: a refactoring of the renderer must not move one pixel.
  World w = scene();
  UnitSpec s2;
  s2.id = "S2";
  s2.pose = {700, 250, 0.35};
  REQUIRE(w.add_unit(s2).ok());
  struct Case {
    const char* unit;
    double head;
    PixelFormat format;
    std::uint64_t expected;
  };
  const Case cases[] = {
      {"S1", 0.0, PixelFormat::bgr24, 0x9c29ee7a949685d5ULL},
      {"S1", 0.0, PixelFormat::uyvy, 0xff9bd9987c97e24dULL},
      {"S1", 0.3, PixelFormat::uyvy, 0x601779a40bbc1ba5ULL},
      {"S1", -0.45, PixelFormat::bgr24, 0xf67f6e985e6588b9ULL},
      {"S2", -0.2, PixelFormat::uyvy, 0xf792cadcc5ecd57fULL},
      {"S2", 1.9, PixelFormat::bgr24, 0xba5d6dcec5a0b3c4ULL},
  };
  for (const Case& c : cases) {
    const std::uint32_t bpp = c.format == PixelFormat::uyvy ? 2 : 3;
    std::vector<std::uint8_t> buf(1920 * 1080 * bpp);
    std::mt19937_64 rng(42);
    REQUIRE(w.render(c.unit, c.head, buf, c.format, 1920 * bpp, rng).ok());
    INFO(c.unit << " head " << c.head << " format " << swarmloc::hal::to_string(c.format));
    CHECK(checksum(buf) == c.expected);
  }
}

TEST_CASE(
    "render: the pixel noise is the clamped sum for every byte and noise value, at any "
    "length and alignment") {
  // Every (byte, noise) pair once: 256 × 256 values, then the same from odd starts and
  // lengths so the 16-byte steps and the scalar tail both meet every pair.
  std::vector<std::uint8_t> bytes;
  std::vector<std::int8_t> noise;
  for (int x = 0; x < 256; ++x)
    for (int d = -128; d < 128; ++d) {
      bytes.push_back(static_cast<std::uint8_t>(x));
      noise.push_back(static_cast<std::int8_t>(d));
    }
  for (const std::size_t start : {std::size_t{0}, std::size_t{1}, std::size_t{7}})
    for (const std::size_t len : {bytes.size() - start, std::size_t{15}, std::size_t{33}}) {
      INFO("start " << start << ", length " << len);
      std::vector<std::uint8_t> row = bytes;
      add_noise_row(row.data() + start, noise.data() + start, len);
      std::size_t wrong = 0;
      for (std::size_t i = 0; i < row.size(); ++i) {
        const int sum = bytes[i] + noise[i];
        const int want = (i < start || i >= start + len) ? bytes[i] : std::clamp(sum, 0, 255);
        wrong += row[i] != want;
      }
      CHECK(wrong == 0);
    }
}
