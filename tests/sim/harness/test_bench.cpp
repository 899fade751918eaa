// The bench (harness/bench.hpp): what a stand-alone simulated device gives. The servo twin
// answers as the configured ID, the LiDAR reads the landmark 2 m ahead through the unit's
// model, the camera shows it on the middle column in the first target's colours.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>

#include "swarmloc/harness/bench.hpp"
#include "swarmloc/runtime/config.hpp"
#include "swarmloc/vision/particle_detector.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;

namespace {

runtime::UnitConfig bench_config() {
  auto c = runtime::parse_unit_config(
      "unit: S1\n"
      "servo: {endpoint: \"sim:\", id: 7, zero_step: 2037}\n"
      "lidar: {endpoint: \"sim:\", require_schedule: false, model: {k: 0.1007, b: 2.6578}}\n"
      "camera: {endpoint: \"sim:\", width: 320, height: 240}\n"
      "targets:\n  - {id: S2, upper: {hue: [84, 96]}, lower: {hue: [149, 161]}}\n",
      "bench.yaml");
  REQUIRE(c.ok());
  return *c;
}

}  // namespace

TEST_CASE("the bench: servo as servo.id, the landmark 2 m ahead to the LiDAR and the camera") {
  const auto cfg = bench_config();
  hal::ManualClock clock;
  auto bench = harness::BenchDevices::create(cfg, clock);
  REQUIRE(bench.ok());
  CHECK((*bench)->describe() == "bench: landmark S2 at 2000 mm straight ahead");
  auto devices = (*bench)->devices().attach(cfg);

  auto ping = devices.servo->probe();
  REQUIRE(ping.ok());
  CHECK(ping->id == 7);
  CHECK(ping->model == 1060);

  REQUIRE(devices.lidar->initialize().ok());
  auto m = devices.lidar->measure(true);
  REQUIRE(m.ok());
  REQUIRE(m->valid);
  // The near face of the landmark: centre distance minus its radius, through f = k d + b.
  const double mm = cfg.lidar_model_or_default().to_mm(m->distance_cm);
  CHECK(std::abs(mm - (harness::kBenchRangeMm - sensing::kLandmarkRadiusMm)) < 30.0);

  REQUIRE(devices.camera->start({}).ok());
  vision::ParticleDetectorConfig dc;
  dc.colours = cfg.targets.front().colours;
  dc.seed = 5;
  vision::ParticleDetector det(dc);
  vision::Detection d;
  for (int i = 0; i < 15; ++i) {
    auto f = devices.camera->next_frame(clock.now() + 1s);
    REQUIRE(f.ok());
    CHECK(f->width == 320);
    auto v = vision::view_of(*f);
    REQUIRE(v.ok());
    auto r = det.detect(*v, f->timestamp);
    REQUIRE(r.ok());
    d = *r;
  }
  devices.camera->stop();
  CHECK(d.detected);
  CHECK(std::abs(d.x - 159.5) < 5.0);
}

TEST_CASE("the bench's landmark wears the colours a detector looks for") {
  vision::LandmarkColours colours;  // the detector's defaults: green over red, red wrapping 179->0
  const auto look = harness::look_for(colours);
  CHECK(colours.upper.contains_hue(look.top.h));
  CHECK(colours.lower.contains_hue(look.bottom.h));
  CHECK(look.top.h == 62);
  CHECK((look.bottom.h == 179 || look.bottom.h <= 8));
}
