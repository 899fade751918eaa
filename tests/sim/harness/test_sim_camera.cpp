// The camera twin wired into a world unit (its own tests are in tests/devices/camera): frames
// stamped the way uvcvideo stamps them (first USB payload), the offset known to the runtime
// only through its calibrated unit config.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>

#include "support/sim_world.hpp"
#include "swarmloc/harness/harness.hpp"
#include "swarmloc/harness/sim_devices.hpp"
#include "swarmloc/sim/scenario.hpp"
#include "swarmloc/sim/world.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;

namespace {

sim::World world_with_s1(double latency_ms, double jitter_ms) {
  sim::CameraModel cam;
  cam.width = 320;
  cam.height = 180;
  sim::World world(sim::Room{}, cam);
  sim::UnitSpec u;
  u.id = "S1";
  u.noise = *sim::noise_preset("ideal");
  u.noise.camera_latency_ms = latency_ms;
  u.noise.camera_latency_jitter_ms = jitter_ms;
  u.known = true;
  u.look.top = *sim::colour_by_name("cyan");
  u.look.bottom = *sim::colour_by_name("magenta");
  REQUIRE(world.add_unit(u).ok());
  test::add_landmark(world, "L1", {3000, 0}, "red", "blue");
  return world;
}

}  // namespace

TEST_CASE(
    "sim camera: a frame is stamped exposure/2 + the camera latency after its mid-exposure, and "
    "not handed out earlier") {
  auto world = world_with_s1(40.0, 0.0);
  harness::SimUnitDevices dev(world, *world.unit("S1"), 10.0, 7);
  auto& cam = dev.camera();
  REQUIRE(cam.start({hal::PixelFormat::uyvy, 320, 180, {1, 30}, 4}).ok());
  const hal::TimePoint t0 = dev.clock().now();  // the first frame's mid-exposure
  constexpr hal::Duration kFrame = std::chrono::nanoseconds(33'333'333);
  for (int k = 0; k < 5; ++k) {
    auto f = cam.next_frame(dev.clock().now() + 1s);
    REQUIRE(f.ok());
    CHECK(f->timestamp == t0 + k * kFrame + 45ms);  // 10 ms exposure / 2 + 40 ms
    CHECK(f->timestamp <= dev.clock().now());       // the host has it only once it arrived
    CHECK(f->timestamp_source == hal::TimestampSource::start_of_exposure);  // what uvcvideo claims
  }
  CHECK(cam.mean_stamp_delay_ms() == Approx(45.0));
}

TEST_CASE(
    "harness: units get the calibrated camera.latency_ms by default, none when uncalibrated") {
  auto world = world_with_s1(25.0, 2.0);
  const harness::UnitPlan plan{"S1", {"L1"}, 10, true};
  harness::HarnessOptions o;
  o.exposure_ms = 8.0;
  const auto calibrated = harness::unit_config_for(world, *world.unit("S1"), plan, o);
  REQUIRE(calibrated.camera_latency_ms.has_value());
  CHECK(*calibrated.camera_latency_ms == Approx(4.0 + 25.0));  // what `camera latency` measures
  o.camera_latency_calibrated = false;
  CHECK_FALSE(
      harness::unit_config_for(world, *world.unit("S1"), plan, o).camera_latency_ms.has_value());
}

TEST_CASE("scenario: a unit's camera latency is read, and an impossible one names its key") {
  const std::string ok =
      "name: x\nunits:\n  - {id: S1, camera_latency_ms: 31, camera_latency_jitter_ms: 0.5}\n";
  auto s = sim::parse_scenario(ok, "s.yaml");
  REQUIRE(s.ok());
  CHECK(s->units[0].noise.camera_latency_ms == Approx(31.0));
  CHECK(s->units[0].noise.camera_latency_jitter_ms == Approx(0.5));
  auto bad =
      sim::parse_scenario("name: x\nunits:\n  - {id: S1, camera_latency_ms: -4}\n", "s.yaml");
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("units[0].camera_latency_ms"));
}
