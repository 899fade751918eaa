// Reconnect after unplug without restarting: the session reopens through its factory.
#include <catch2/catch.hpp>

#include "swarmloc/camera/camera_session.hpp"
#include "swarmloc/hal/borrowed_video.hpp"
#include "swarmloc/hal/mock/mock_video.hpp"

using namespace swarmloc;
using namespace swarmloc::camera;
using namespace std::chrono_literals;

namespace {
// The factory hands out opens of one mock camera (hal::BorrowedVideoSource) that the test
// unplugs and replugs.
using Borrowed = hal::BorrowedVideoSource;

hal::Status fill(std::uint32_t, hal::TimePoint, const hal::VideoConfig& c,
                 hal::mock::MockFrame& f) {
  f.stride = c.width * 2;
  f.data.assign(std::size_t{f.stride} * c.height, 0x80);
  return {};
}
}  // namespace

TEST_CASE("camera session picks a mode, stamps mid-exposure and survives an unplug") {
  hal::ManualClock clock;
  hal::mock::MockVideoSource mock(clock,
                                  {{hal::PixelFormat::mjpeg, 1920, 1080, {{1, 30}}},
                                   {hal::PixelFormat::uyvy, 1920, 1080, {{1, 30}, {1, 15}}}},
                                  fill);
  bool plugged = true;
  VideoFactory factory = [&]() -> hal::Result<std::unique_ptr<hal::VideoSource>> {
    if (!plugged) return hal::make_error(hal::ErrorKind::not_found, "no /dev/video0");
    mock.reconnect();
    return std::unique_ptr<hal::VideoSource>(new Borrowed(mock));
  };
  SessionConfig cfg;
  cfg.colour_lock = ColourLock{200, 4600};
  CameraSession cam(factory, cfg, clock);
  const hal::TimePoint opened = clock.now();
  REQUIRE(cam.open().ok());
  CHECK(cam.video_config().format == hal::PixelFormat::uyvy);
  CHECK(cam.modes().size() == 2);
  CHECK(mock.get_control(hal::VideoControl::auto_exposure).value() == 0);

  auto f = cam.next_frame(clock.now() + 1s);
  REQUIRE(f.ok());
  // mock frames are stamped at capture start; the session moves them by exposure / 2 = 10 ms
  const auto frame_time =
      std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double>(1.0 / 30));
  CHECK(f->timestamp == opened + frame_time + 10ms);

  mock.disconnect();
  plugged = false;
  CHECK(cam.next_frame(clock.now() + 1s).error().kind == hal::ErrorKind::disconnected);
  CHECK_FALSE(cam.is_open());
  clock.advance(2s);
  CHECK_FALSE(cam.next_frame(clock.now() + 1s).ok());  // still unplugged: reopen fails
  plugged = true;
  CHECK(cam.next_frame(clock.now() + 1s).error().kind == hal::ErrorKind::disconnected);  // too soon
  clock.advance(2s);
  auto g = cam.next_frame(clock.now() + 1s);
  REQUIRE(g.ok());
  CHECK(cam.reconnects() == 1);
  CHECK(mock.start_count() == 2);
  CHECK(cam.stats().frames == 2);
}

namespace {
struct OneMock {
  hal::ManualClock clock;
  hal::mock::MockVideoSource mock{clock, {{hal::PixelFormat::uyvy, 640, 480, {{1, 30}}}}, fill};
  VideoFactory factory = [this]() -> hal::Result<std::unique_ptr<hal::VideoSource>> {
    return std::unique_ptr<hal::VideoSource>(new Borrowed(mock));
  };
  SessionConfig config(int reopen_after) {
    SessionConfig c;
    c.mode.width = 640;
    c.mode.height = 480;
    c.reopen_after_timeouts = reopen_after;
    return c;
  }
};
}  // namespace

TEST_CASE(
    "camera session: a stalled camera is reopened after reopen_after_timeouts timeouts in a row") {
  OneMock m;
  CameraSession cam(m.factory, m.config(3), m.clock);
  REQUIRE(cam.open().ok());
  REQUIRE(cam.next_frame(m.clock.now() + 1s).ok());
  m.mock.stall();
  for (int i = 0; i < 2; ++i)
    CHECK(cam.next_frame(m.clock.now() + 100ms).error().kind == hal::ErrorKind::timeout);
  CHECK(m.mock.start_count() == 1);
  auto third = cam.next_frame(m.clock.now() + 100ms);
  REQUIRE_FALSE(third.ok());
  CHECK(third.error().kind == hal::ErrorKind::timeout);
  CHECK_THAT(third.error().message, Catch::Contains("3 in a row: camera reopened"));
  CHECK(m.mock.start_count() == 2);
  CHECK(cam.is_open());
  REQUIRE(cam.next_frame(m.clock.now() + 1s).ok());  // frames flow again
  CHECK(cam.stats().timeout_reopens == 1);
  CHECK(cam.stats().frames == 2);
  CHECK(cam.reconnects() == 0);  // not an unplug
}

TEST_CASE("camera session: timeouts with frames between them never add up to a reopen") {
  OneMock m;
  CameraSession cam(m.factory, m.config(2), m.clock);
  REQUIRE(cam.open().ok());
  for (int i = 0; i < 4; ++i) {
    CHECK(cam.next_frame(m.clock.now() + 1ms).error().kind == hal::ErrorKind::timeout);
    CHECK(cam.next_frame(m.clock.now() + 1s).ok());
  }
  CHECK(m.mock.start_count() == 1);
  CHECK(cam.stats().timeout_reopens == 0);
}

TEST_CASE("camera session: reopen_after_timeouts 0 never reopens") {
  OneMock m;
  CameraSession cam(m.factory, m.config(0), m.clock);
  REQUIRE(cam.open().ok());
  m.mock.stall();
  for (int i = 0; i < 20; ++i)
    CHECK(cam.next_frame(m.clock.now() + 100ms).error().kind == hal::ErrorKind::timeout);
  CHECK(m.mock.start_count() == 1);
}

TEST_CASE(
    "camera session: a queue error is restarted in place by the source, counted, and not a "
    "reopen") {
  OneMock m;
  CameraSession cam(m.factory, m.config(3), m.clock);
  REQUIRE(cam.open().ok());
  REQUIRE(cam.next_frame(m.clock.now() + 1s).ok());
  m.mock.queue_error();
  REQUIRE(cam.next_frame(m.clock.now() + 1s).ok());
  CHECK(cam.stats().stream_restarts == 1);
  CHECK(m.mock.start_count() == 1);
}
