// The video double behaves like the V4L2 backend the camera code is written against.
#include <catch2/catch.hpp>

#include "swarmloc/hal/mock/mock_video.hpp"

using namespace swarmloc::hal;
using namespace std::chrono_literals;

namespace {
std::vector<VideoMode> one_mode() {
  return {VideoMode{PixelFormat::uyvy, 64, 32, {{1, 30}, {1, 15}}}};
}
Status fill(std::uint32_t seq, TimePoint, const VideoConfig& c, mock::MockFrame& out) {
  out.stride = c.width * 2;
  out.data.assign(std::size_t{out.stride} * c.height, static_cast<std::uint8_t>(seq));
  return {};
}
VideoConfig cfg() {
  return VideoConfig{PixelFormat::uyvy, 64, 32, {1, 30}, 4};
}
}  // namespace

TEST_CASE("mock video delivers frames at the frame interval with monotonic timestamps") {
  ManualClock clock;
  mock::MockVideoSource cam(clock, one_mode(), fill);
  REQUIRE(cam.start(cfg()).ok());
  const TimePoint t0 = clock.now();
  auto f1 = cam.next_frame(clock.now() + 1s);
  REQUIRE(f1.ok());
  CHECK(f1->sequence == 0);
  CHECK(f1->timestamp - t0 >= 33ms);
  CHECK(f1->data[0] == 0);
  auto f2 = cam.next_frame(clock.now() + 1s);
  REQUIRE(f2.ok());
  CHECK(f2->sequence == 1);
  CHECK(f2->timestamp > f1->timestamp);
  CHECK(f2->dropped_before == 0);
}

TEST_CASE("a slow consumer gets only the newest frame, older ones count as stale") {
  ManualClock clock;
  mock::MockVideoSource cam(clock, one_mode(), fill);
  REQUIRE(cam.start(cfg()).ok());
  REQUIRE(cam.next_frame(clock.now() + 1s).ok());
  clock.advance(140ms);  // four frame times of processing
  auto f = cam.next_frame(clock.now());
  REQUIRE(f.ok());
  CHECK(f->sequence == 4);
  CHECK(f->dropped_before == 0);
  CHECK(cam.stats().skipped_stale == 3);
}

TEST_CASE("lost frames show up as sequence gaps and dropped counts") {
  ManualClock clock;
  mock::MockVideoSource cam(clock, one_mode(), fill);
  REQUIRE(cam.start(cfg()).ok());
  REQUIRE(cam.next_frame(clock.now() + 1s).ok());
  cam.drop_next(2);
  auto f = cam.next_frame(clock.now() + 1s);
  REQUIRE(f.ok());
  CHECK(f->sequence == 3);
  CHECK(f->dropped_before == 2);
  CHECK(cam.stats().dropped == 2);
}

TEST_CASE("mock video times out, refuses modes it does not offer, and unplugs") {
  ManualClock clock;
  mock::MockVideoSource cam(clock, one_mode(), fill);
  VideoConfig bad = cfg();
  bad.width = 1920;
  CHECK(cam.start(bad).error().kind == ErrorKind::unsupported);
  bad = cfg();
  bad.buffer_count = 2;
  CHECK(cam.start(bad).error().kind == ErrorKind::invalid_argument);
  REQUIRE(cam.start(cfg()).ok());
  CHECK(cam.next_frame(clock.now() + 10ms).error().kind == ErrorKind::timeout);
  cam.disconnect();
  CHECK(cam.next_frame(clock.now() + 1s).error().kind == ErrorKind::disconnected);
  CHECK(cam.modes().error().kind == ErrorKind::disconnected);
  cam.reconnect();
  REQUIRE(cam.start(cfg()).ok());
  CHECK(cam.start_count() == 2);
  CHECK(cam.next_frame(clock.now() + 1s).ok());
}

TEST_CASE("mock video: a queue error is cleared by a stream restart and frames flow again") {
  ManualClock clock;
  mock::MockVideoSource cam(clock, one_mode(), fill);
  REQUIRE(cam.start(cfg()).ok());
  REQUIRE(cam.next_frame(clock.now() + 1s).ok());
  cam.queue_error();
  auto f = cam.next_frame(clock.now() + 1s);
  REQUIRE(f.ok());
  CHECK(f->sequence == 0);  // a new stream counts from 0
  CHECK(cam.stats().stream_restarts == 1);
  CHECK(cam.start_count() == 1);  // restarted in place, not reopened
  CHECK(cam.next_frame(clock.now() + 1s).ok());
  CHECK(cam.stats().stream_restarts == 1);
}

TEST_CASE(
    "mock video: a stall times out at every deadline until the device is stopped and started") {
  ManualClock clock;
  mock::MockVideoSource cam(clock, one_mode(), fill);
  REQUIRE(cam.start(cfg()).ok());
  cam.stall();
  for (int i = 0; i < 3; ++i) {
    const TimePoint deadline = clock.now() + 200ms;
    CHECK(cam.next_frame(deadline).error().kind == ErrorKind::timeout);
    CHECK(clock.now() == deadline);  // it waited like a poll() that saw nothing
  }
  cam.stop();
  REQUIRE(cam.start(cfg()).ok());
  CHECK(cam.next_frame(clock.now() + 1s).ok());
}

TEST_CASE("mock video controls read back and unknown ones are unsupported") {
  ManualClock clock;
  mock::MockVideoSource cam(clock, one_mode(), fill);
  REQUIRE(cam.set_control(VideoControl::exposure_absolute, 100).ok());
  CHECK(cam.get_control(VideoControl::exposure_absolute).value() == 100);
  cam.set_supported_controls({VideoControl::exposure_absolute});
  CHECK(cam.set_control(VideoControl::gain, 3).error().kind == ErrorKind::unsupported);
}

TEST_CASE(
    "mock video: with an arrival delay a frame is handed out, stamped, when it reaches the host") {
  ManualClock clock;
  std::vector<TimePoint> captured;
  auto record = [&](std::uint32_t seq, TimePoint t, const VideoConfig& c, mock::MockFrame& out) {
    captured.push_back(t);
    return fill(seq, t, c, out);
  };
  mock::FrameTiming timing{0, [](std::int64_t k) { return 20ms + k * 1ms; },
                           TimestampSource::end_of_frame};
  mock::MockVideoSource cam(clock, one_mode(), record, "late", timing);
  REQUIRE(cam.start(cfg()).ok());
  const TimePoint t0 = clock.now();
  CHECK(cam.next_frame(t0 + 19ms).error().kind == ErrorKind::timeout);  // exposed, not yet in
  auto f = cam.next_frame(clock.now() + 1s);
  REQUIRE(f.ok());
  CHECK(f->sequence == 0);
  CHECK(captured.back() == t0);  // first_capture 0: frame 0 at STREAMON
  CHECK(f->timestamp == t0 + 20ms);
  CHECK(clock.now() == t0 + 20ms);
  CHECK(f->timestamp_source == TimestampSource::end_of_frame);
  auto g = cam.next_frame(clock.now() + 1s);
  REQUIRE(g.ok());
  CHECK(g->timestamp == t0 + std::chrono::nanoseconds(33'333'333) + 21ms);
}

TEST_CASE(
    "mock video: a lost frame is the one the host would have been handed, older queued ones stay "
    "stale") {
  ManualClock clock;
  mock::MockVideoSource cam(clock, one_mode(), fill);
  REQUIRE(cam.start(cfg()).ok());
  REQUIRE(cam.next_frame(clock.now() + 1s).ok());  // sequence 0
  clock.advance(110ms);                            // 1, 2 and 3 are queued
  cam.drop_next(1);
  auto f = cam.next_frame(clock.now() + 1s);
  REQUIRE(f.ok());
  CHECK(f->sequence == 4);  // 3 was lost, the host waited for 4
  CHECK(f->dropped_before == 1);
  CHECK(cam.stats().skipped_stale == 2);
  CHECK(cam.stats().dropped == 1);
  CHECK_FALSE(cam.disconnected());
}
