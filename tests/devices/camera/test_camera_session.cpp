// Reconnect after unplug without restarting: the session reopens through its factory.
#include <catch2/catch.hpp>

#include "swarmloc/camera/camera_session.hpp"
#include "swarmloc/hal/mock/mock_video.hpp"

using namespace swarmloc;
using namespace swarmloc::camera;
using namespace std::chrono_literals;

namespace {
// The factory hands out views of one mock camera that the test unplugs and replugs.
class Borrowed final : public hal::VideoSource {
 public:
  explicit Borrowed(hal::VideoSource& s) : s_(s), base_(s.stats()) {}
  hal::Result<std::vector<hal::VideoMode>> modes() override { return s_.modes(); }
  hal::Status start(const hal::VideoConfig& c) override { return s_.start(c); }
  hal::Result<hal::FrameView> next_frame(hal::TimePoint d) override { return s_.next_frame(d); }
  void stop() override { s_.stop(); }
  hal::Status set_control(hal::VideoControl c, std::int32_t v) override { return s_.set_control(c, v); }
  hal::Result<std::int32_t> get_control(hal::VideoControl c) override { return s_.get_control(c); }
  // like a freshly opened device: counts start at zero
  [[nodiscard]] hal::VideoStats stats() const override {
    auto v = s_.stats();
    return {v.frames - base_.frames, v.dropped - base_.dropped, v.skipped_stale - base_.skipped_stale};
  }
  [[nodiscard]] std::string describe() const override { return s_.describe(); }

 private:
  hal::VideoSource& s_;
  hal::VideoStats base_;
};

hal::Status fill(std::uint32_t, hal::TimePoint, const hal::VideoConfig& c, hal::mock::MockFrame& f) {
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
  const auto frame_time = std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double>(1.0 / 30));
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
