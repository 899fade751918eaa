// The particle detector of thesis §3.3.2 and the OpenCV baseline on synthetic frames: a
// rendered two-colour cylinder at known pixel positions and sizes (0.5-8 m at the thesis's
// 60.2 deg FOV), clutter of the same hues, sensor noise and occlusion.
#include <catch2/catch.hpp>
#include <cmath>

#include "swarmloc/vision/opencv_baseline.hpp"
#include "swarmloc/vision/particle_detector.hpp"
#include "swarmloc/vision/render.hpp"

using namespace swarmloc::vision;
using swarmloc::hal::TimePoint;

namespace {

// Hue-alike clutter: green and red objects, alone or side by side, never green stacked on red
// (which would be a landmark).
std::vector<ColourBox> clutter() {
  const Bgr green = hsv_to_bgr({62, 190, 170}), red = hsv_to_bgr({2, 200, 180});
  const Bgr red2 = hsv_to_bgr({176, 210, 160});
  return {{100, 100, 160, 90, green}, {1500, 120, 120, 200, red}, {300, 800, 80, 80, red2},
          {1300, 820, 90, 60, green}, {1391, 820, 90, 60, red},  // side by side
          {700, 950, 300, 40, green}, {1700, 600, 60, 300, red}};
}

Scene scene_at(double distance_m, double cx, double cy, std::uint64_t seed = 1,
               bool with_clutter = true) {
  Scene s;
  s.seed = seed;
  s.noise_sigma = 6;
  if (with_clutter) s.clutter = clutter();
  RenderedLandmark l;
  const PixelSize size = landmark_size_px(distance_m);
  l.cx = cx;
  l.cy = cy;
  l.width_px = size.width_px;
  l.height_px = size.height_px;
  s.landmark = l;
  return s;
}

TimePoint frame_time(int k) {
  return TimePoint{std::chrono::milliseconds(33 * k)};
}

// Runs `iterations` detector steps on one frame (the thesis reuses the last image when no new
// one has arrived) and returns the last output.
Detection run(Detector& d, const ImageView& img, int iterations, int t0 = 0) {
  Detection out;
  for (int k = 0; k < iterations; ++k) {
    auto r = d.detect(img, frame_time(t0 + k));
    REQUIRE(r.ok());
    out = *r;
  }
  return out;
}

}  // namespace

TEST_CASE("landmark_size_px follows the pinhole model at the thesis FOV") {
  const PixelSize at8 = landmark_size_px(8.0);
  // f = 960 / tan(30.1 deg) = 1660 px
  CHECK(at8.width_px == Approx(1660.4 * 0.106 / 8).epsilon(0.01));
  CHECK(at8.height_px == Approx(1660.4 * 0.2 / 8).epsilon(0.01));
  CHECK(landmark_size_px(0.5).height_px == Approx(16 * at8.height_px));
}

TEST_CASE(
    "particle detector finds the centre within 2 px from 0.5 to 8 m, with clutter and noise") {
  struct Case {
    double distance;
    double cx, cy;
    PixelFormat format;
  };
  const Case cases[] = {
      {0.5, 960, 540, PixelFormat::uyvy},       {1.0, 700.3, 480.6, PixelFormat::bgr24},
      {2.0, 1210.5, 610.2, PixelFormat::yuyv},  {4.0, 420.8, 300.4, PixelFormat::uyvy},
      {6.0, 1620.2, 700.7, PixelFormat::bgr24}, {8.0, 1000.6, 520.3, PixelFormat::uyvy}};
  for (const auto& c : cases) {
    CAPTURE(c.distance, c.cx, c.cy, to_string(c.format));
    auto frame = render_frame(scene_at(c.distance, c.cx, c.cy), c.format);
    REQUIRE(frame.ok());
    ParticleDetector det(ParticleDetectorConfig{});
    const Detection d = run(det, frame->view(), 40);
    CHECK(d.detected);
    CHECK(std::abs(d.x - c.cx) < 2.0);
    CHECK(std::abs(d.y - c.cy) < 2.0);
    // the sampled separation says how big the landmark looks (one section centre to the other)
    const double expected_size = landmark_size_px(c.distance).height_px / 2;
    CHECK(d.size_px > 0.2 * expected_size);
    CHECK(d.size_px < 1.2 * expected_size);
    CHECK(d.timestamp == frame_time(39));
  }
}

TEST_CASE("no detection on frames without the landmark, even with same-hue clutter") {
  Scene s = scene_at(2.0, 960, 540, 5);
  s.landmark.reset();
  auto frame = render_frame(s, PixelFormat::uyvy);
  REQUIRE(frame.ok());
  ParticleDetector det(ParticleDetectorConfig{});
  int detections = 0;
  for (int k = 0; k < 60; ++k) {
    auto r = det.detect(frame->view(), frame_time(k));
    REQUIRE(r.ok());
    detections += r->detected ? 1 : 0;
    CHECK(r->support == 0);
  }
  CHECK(detections == 0);

  OpenCvBaselineDetector base;
  auto b = base.detect(frame->view(), frame_time(0));
  REQUIRE(b.ok());
  CHECK_FALSE(b->detected);
}

TEST_CASE("partial occlusion of the landmark's top keeps the horizontal centre within 2 px") {
  Scene s = scene_at(2.0, 900.4, 500.0, 9);
  const PixelSize size = landmark_size_px(2.0);
  // an occluder across the upper 40 % of the upper section
  s.occluders.push_back({800, static_cast<int>(500 - size.height_px / 2) - 5, 200,
                         static_cast<int>(0.4 * size.height_px / 2) + 5, Bgr{40, 40, 40}});
  auto frame = render_frame(s, PixelFormat::uyvy);
  REQUIRE(frame.ok());
  ParticleDetector det(ParticleDetectorConfig{});
  const Detection d = run(det, frame->view(), 40);
  CHECK(d.detected);
  CHECK(std::abs(d.x - 900.4) < 2.0);
}

TEST_CASE("the landmark is reacquired within a few frames after a full occlusion (Fig. 3.11)") {
  const double cx = 1100, cy = 600;
  Scene visible = scene_at(3.0, cx, cy, 21);
  Scene hidden = visible;
  hidden.occluders.push_back(
      {static_cast<int>(cx) - 60, static_cast<int>(cy) - 100, 120, 200, Bgr{60, 70, 80}});
  auto fv = render_frame(visible, PixelFormat::uyvy);
  auto fh = render_frame(hidden, PixelFormat::uyvy);
  REQUIRE(fv.ok());
  REQUIRE(fh.ok());
  ParticleDetector det(ParticleDetectorConfig{});
  REQUIRE(run(det, fv->view(), 30).detected);

  // (a1)-(a3): occluded, the samples diverge and the detection is dropped
  int k = 30;
  Detection d;
  for (int i = 0; i < 10; ++i) d = run(det, fh->view(), 1, k++);
  CHECK_FALSE(d.detected);
  CHECK(d.spread_px > 100);

  // (b1)-(b3): revealed again
  int frames_to_reacquire = -1;
  for (int i = 0; i < 30; ++i) {
    d = run(det, fv->view(), 1, k++);
    if (d.detected) {
      frames_to_reacquire = i + 1;
      break;
    }
  }
  CAPTURE(frames_to_reacquire);
  CHECK(frames_to_reacquire > 0);
  CHECK(frames_to_reacquire <= 8);
  for (int i = 0; i < 5; ++i) d = run(det, fv->view(), 1, k++);
  CHECK(std::abs(d.x - cx) < 2.0);
}

TEST_CASE("a landmark moving across the image stays tracked") {
  ParticleDetector det(ParticleDetectorConfig{});
  Scene s = scene_at(3.0, 600, 540, 1, false);
  s.noise_sigma = 4;
  auto f0 = render_frame(s, PixelFormat::uyvy);
  REQUIRE(f0.ok());
  REQUIRE(run(det, f0->view(), 30).detected);
  // 6 px per frame: a 0.15 m/s robot crossing at 1 m (thesis §5.2 speeds) is ~8 px/frame at 30 fps
  int lost = 0;
  double worst = 0;
  for (int k = 1; k <= 20; ++k) {
    s.landmark->cx = 600 + 6.0 * k;
    s.seed = static_cast<std::uint64_t>(k);
    auto f = render_frame(s, PixelFormat::uyvy);
    REQUIRE(f.ok());
    const Detection d = run(det, f->view(), 1, 30 + k);
    if (!d.detected)
      ++lost;
    else
      worst = std::max(worst, std::abs(d.x - s.landmark->cx));
  }
  CHECK(lost == 0);
  CHECK(worst < 8.0);  // lags the target by about a frame's motion at most
}

TEST_CASE("the detector is deterministic for a fixed seed") {
  auto frame = render_frame(scene_at(4.0, 800, 400, 3), PixelFormat::bgr24);
  REQUIRE(frame.ok());
  ParticleDetectorConfig cfg;
  cfg.seed = 42;
  ParticleDetector a(cfg), b(cfg);
  for (int k = 0; k < 10; ++k) {
    const Detection da = run(a, frame->view(), 1, k), db = run(b, frame->view(), 1, k);
    CHECK(da.x == db.x);
    CHECK(da.y == db.y);
    CHECK(da.spread_px == db.spread_px);
  }
  // reset() restarts the same sequence
  a.reset();
  ParticleDetector c(cfg);
  CHECK(run(a, frame->view(), 3).x == run(c, frame->view(), 3).x);
  cfg.seed = 43;
  ParticleDetector other(cfg);
  CHECK(run(other, frame->view(), 1).x != run(c, frame->view(), 1).x);
}

TEST_CASE("OpenCV baseline finds the same centre within 2 px") {
  for (double dist : {0.5, 2.0, 8.0}) {
    CAPTURE(dist);
    auto frame = render_frame(scene_at(dist, 1010.3, 530.6, 4), PixelFormat::uyvy);
    REQUIRE(frame.ok());
    OpenCvBaselineDetector base;
    auto d = base.detect(frame->view(), frame_time(1));
    REQUIRE(d.ok());
    CHECK(d->detected);
    CHECK(std::abs(d->x - 1010.3) < 2.0);
    CHECK(std::abs(d->y - 530.6) < 2.0);
  }
}

TEST_CASE("detectors refuse frames they cannot sample, naming the format") {
  std::vector<std::uint8_t> jpeg(1000);
  const ImageView v{jpeg.data(), PixelFormat::mjpeg, 20, 10, 0};
  ParticleDetector det(ParticleDetectorConfig{});
  auto r = det.detect(v, frame_time(0));
  REQUIRE_FALSE(r.ok());
  CHECK_THAT(r.error().message, Catch::Contains("MJPG"));
  const ImageView tiny{jpeg.data(), PixelFormat::bgr24, 3, 3, 9};
  CHECK_FALSE(det.detect(tiny, frame_time(0)).ok());
}

TEST_CASE("detector configuration validates every setting") {
  ParticleDetectorConfig c;
  CHECK(ParticleDetector::create(c).ok());
  c.particles = 0;
  CHECK_THAT(ParticleDetector::create(c).error().message, Catch::Contains("particles"));
  c = {};
  c.miss_weight = 2.0;
  CHECK_THAT(ParticleDetector::create(c).error().message, Catch::Contains("miss_weight"));
  c = {};
  c.min_half_separation_px = 50;
  c.max_half_separation_px = 10;
  CHECK_FALSE(c.validate().ok());
}
