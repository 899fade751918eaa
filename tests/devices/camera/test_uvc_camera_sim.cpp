// The camera twin: frames stamped the way uvcvideo stamps them (first USB payload), and its
// test face (lost frames, unplug, queue error, stall), one fixture per case.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <vector>

#include "swarmloc/camera/sim/uvc_camera_sim.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;
using camera::sim::UvcCameraSim;

namespace {

constexpr hal::Duration kFrame = std::chrono::nanoseconds(33'333'333);  // 30 fps

struct Twin {
  hal::ManualClock clock;
  std::vector<hal::TimePoint> mids;  // what the generator was asked to draw
  UvcCameraSim cam;
  explicit Twin(UvcCameraSim::Timing timing = {10.0, 40.0, 0.0})
      : cam(
            clock, 64, 32,
            [this](std::uint32_t seq, hal::TimePoint mid, const hal::VideoConfig& c,
                   hal::mock::MockFrame& out) {
              mids.push_back(mid);
              out.stride = c.width * 2;
              out.data.assign(std::size_t{out.stride} * c.height, static_cast<std::uint8_t>(seq));
              return hal::Status{};
            },
            timing, 7) {}
  static hal::VideoConfig config() { return {hal::PixelFormat::uyvy, 64, 32, {1, 30}, 4}; }
};

}  // namespace

TEST_CASE(
    "camera twin: a frame is stamped exposure/2 + the camera latency after its mid-exposure, and "
    "not handed out earlier") {
  Twin t;
  REQUIRE(t.cam.start(Twin::config()).ok());
  const hal::TimePoint t0 = t.clock.now();  // the first frame's mid-exposure
  for (int k = 0; k < 5; ++k) {
    auto f = t.cam.next_frame(t.clock.now() + 1s);
    REQUIRE(f.ok());
    CHECK(f->timestamp == t0 + k * kFrame + 45ms);  // 10 ms exposure / 2 + 40 ms
    CHECK(f->timestamp <= t.clock.now());           // the host has it only once it arrived
    CHECK(f->timestamp_source == hal::TimestampSource::start_of_exposure);  // what uvcvideo claims
    CHECK(t.mids.back() == t0 + k * kFrame);  // the image is of its mid-exposure instant
    CHECK(f->sequence == static_cast<std::uint32_t>(k));
  }
  CHECK(t.cam.mean_stamp_delay_ms() == Approx(45.0));
}

TEST_CASE(
    "camera twin: the latency jitters per frame around its mean, the same for a frame however it "
    "is asked for") {
  Twin t({10.0, 25.0, 2.0});
  double sum = 0, sum2 = 0;
  constexpr int n = 400;
  for (int k = 0; k < n; ++k) {
    const double ms = std::chrono::duration<double, std::milli>(t.cam.stamp_delay(k)).count();
    sum += ms;
    sum2 += ms * ms;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  CHECK(mean == Approx(30.0).margin(0.4));
  CHECK(sd == Approx(2.0).margin(0.4));
  CHECK(t.cam.stamp_delay(17) == t.cam.stamp_delay(17));
  REQUIRE(t.cam.start(Twin::config()).ok());
  const hal::TimePoint t0 = t.clock.now();
  for (int k = 0; k < 3; ++k) {
    auto f = t.cam.next_frame(t.clock.now() + 1s);
    REQUIRE(f.ok());
    CHECK(f->timestamp == t0 + k * kFrame + t.cam.stamp_delay(k));
  }
}

TEST_CASE(
    "camera twin: the exposure control times the frames, and an exposure below 100 us is refused") {
  Twin t;
  CHECK(t.cam.get_control(hal::VideoControl::exposure_absolute).value() == 100);  // 10 ms
  CHECK(t.cam.get_control(hal::VideoControl::auto_exposure).value() == 1);  // auto at power-up
  CHECK(t.cam.set_control(hal::VideoControl::exposure_absolute, 0).error().kind ==
        hal::ErrorKind::invalid_argument);
  REQUIRE(t.cam.set_control(hal::VideoControl::exposure_absolute, 80).ok());
  CHECK(t.cam.mean_stamp_delay_ms() == Approx(44.0));
  REQUIRE(t.cam.start(Twin::config()).ok());
  const hal::TimePoint t0 = t.clock.now();
  auto f = t.cam.next_frame(t.clock.now() + 1s);
  REQUIRE(f.ok());
  CHECK(f->timestamp == t0 + 44ms);
}

TEST_CASE("camera twin: one UYVY mode at its size at 30 fps, and no other size") {
  Twin t;
  auto modes = t.cam.modes();
  REQUIRE(modes.ok());
  REQUIRE(modes->size() == 1);
  CHECK((*modes)[0].format == hal::PixelFormat::uyvy);
  CHECK((*modes)[0].width == 64);
  CHECK((*modes)[0].height == 32);
  auto bad = Twin::config();
  bad.width = 1920;
  CHECK(t.cam.start(bad).error().kind == hal::ErrorKind::unsupported);
}

TEST_CASE(
    "camera twin: lost frames use up their sequence numbers and the host waits for the next one") {
  Twin t;
  REQUIRE(t.cam.start(Twin::config()).ok());
  const hal::TimePoint t0 = t.clock.now();
  REQUIRE(t.cam.next_frame(t.clock.now() + 1s).ok());
  t.cam.drop_next(2);
  auto f = t.cam.next_frame(t.clock.now() + 1s);
  REQUIRE(f.ok());
  CHECK(f->sequence == 3);
  CHECK(f->dropped_before == 2);
  CHECK(f->timestamp == t0 + 3 * kFrame + 45ms);
  CHECK(t.cam.stats().dropped == 2);
  CHECK(t.cam.stats().frames == 2);
}

TEST_CASE(
    "camera twin: a slow consumer gets the newest frame that has arrived, older ones count as "
    "stale") {
  Twin t;
  REQUIRE(t.cam.start(Twin::config()).ok());
  const hal::TimePoint t0 = t.clock.now();
  REQUIRE(t.cam.next_frame(t.clock.now() + 1s).ok());
  t.clock.advance_to(t0 + 4 * kFrame + 44ms);  // frame 4 is exposed but not in yet
  auto f = t.cam.next_frame(t.clock.now());
  REQUIRE(f.ok());
  CHECK(f->sequence == 3);
  CHECK(t.cam.stats().skipped_stale == 2);
}

TEST_CASE(
    "camera twin: a queue error restarts streaming in place, the first new frame an exposure and "
    "latency later") {
  Twin t;
  REQUIRE(t.cam.start(Twin::config()).ok());
  REQUIRE(t.cam.next_frame(t.clock.now() + 1s).ok());
  t.cam.queue_error();
  const hal::TimePoint restart = t.clock.now();
  auto f = t.cam.next_frame(t.clock.now() + 1s);
  REQUIRE(f.ok());
  CHECK(f->sequence == 0);  // a new stream counts from 0
  CHECK(f->timestamp == restart + 45ms);
  CHECK(t.cam.stats().stream_restarts == 1);
}

TEST_CASE(
    "camera twin: a stall times out at every deadline until the device is stopped and started") {
  Twin t;
  REQUIRE(t.cam.start(Twin::config()).ok());
  t.cam.stall();
  CHECK(t.cam.stalled());
  for (int i = 0; i < 3; ++i) {
    const hal::TimePoint deadline = t.clock.now() + 200ms;
    CHECK(t.cam.next_frame(deadline).error().kind == hal::ErrorKind::timeout);
    CHECK(t.clock.now() == deadline);  // it waited like a poll() that saw nothing
  }
  t.cam.stop();
  CHECK_FALSE(t.cam.stalled());
  REQUIRE(t.cam.start(Twin::config()).ok());
  CHECK(t.cam.next_frame(t.clock.now() + 1s).ok());
}

TEST_CASE(
    "camera twin: unplugged, every call fails with disconnected until it is plugged back and "
    "started") {
  Twin t;
  REQUIRE(t.cam.start(Twin::config()).ok());
  t.cam.disconnect();
  CHECK(t.cam.disconnected());
  CHECK(t.cam.next_frame(t.clock.now() + 1s).error().kind == hal::ErrorKind::disconnected);
  CHECK(t.cam.start(Twin::config()).error().kind == hal::ErrorKind::disconnected);
  CHECK(t.cam.set_control(hal::VideoControl::exposure_absolute, 0).error().kind ==
        hal::ErrorKind::disconnected);
  t.cam.reconnect();
  CHECK_FALSE(t.cam.disconnected());
  REQUIRE(t.cam.start(Twin::config()).ok());
  CHECK(t.cam.next_frame(t.clock.now() + 1s).ok());
}
