// Camera setup over the HAL: mode choice from enumerated modes, colour lock, decoding, and the
// See3CAM HID protocol against a HID double answering like qtcam says the camera does.
#include <algorithm>
#include <catch2/catch.hpp>

#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "swarmloc/camera/camera.hpp"
#include "swarmloc/camera/see3cam.hpp"
#include "swarmloc/hal/mock/mock_hid.hpp"
#include "swarmloc/hal/mock/mock_video.hpp"

using namespace swarmloc;
using namespace swarmloc::camera;
using hal::PixelFormat;
using namespace std::chrono_literals;

TEST_CASE("choose_mode prefers the exact size in UYVY at the nearest frame rate") {
  const std::vector<hal::VideoMode> modes{
      {PixelFormat::mjpeg, 1920, 1080, {{1, 30}, {1, 15}}},
      {PixelFormat::uyvy, 1920, 1080, {{1, 15}, {1, 24}}},  // USB 2: no 30 fps uncompressed
      {PixelFormat::uyvy, 1280, 720, {{1, 60}}},
  };
  auto c = choose_mode(modes, ModeRequest{});
  REQUIRE(c.ok());
  CHECK(c->format == PixelFormat::uyvy);
  CHECK(c->width == 1920);
  CHECK(c->interval.fps() == Approx(24));
  ModeRequest mjpeg_first;
  mjpeg_first.formats = {PixelFormat::mjpeg, PixelFormat::uyvy};
  CHECK(choose_mode(modes, mjpeg_first)->format == PixelFormat::mjpeg);
  ModeRequest odd;
  odd.width = 1300;
  odd.height = 700;
  CHECK(choose_mode(modes, odd)->width == 1280);  // nearest size when none is exact
  CHECK(choose_mode({{PixelFormat::gray8, 640, 480, {{1, 30}}}}, ModeRequest{}).error().kind ==
        hal::ErrorKind::not_found);
}

TEST_CASE("lock_colour_controls turns auto exposure and white balance off and sets the values") {
  hal::ManualClock clock;
  hal::mock::MockVideoSource cam(clock, {}, nullptr);
  REQUIRE(lock_colour_controls(cam, ColourLock{120, 5000}).ok());
  CHECK(cam.get_control(hal::VideoControl::auto_exposure).value() == 0);
  CHECK(cam.get_control(hal::VideoControl::exposure_absolute).value() == 120);
  CHECK(cam.get_control(hal::VideoControl::auto_white_balance).value() == 0);
  CHECK(cam.get_control(hal::VideoControl::white_balance_temperature).value() == 5000);
  cam.set_supported_controls({hal::VideoControl::exposure_absolute});
  CHECK(lock_colour_controls(cam, ColourLock{}).error().kind == hal::ErrorKind::unsupported);
}

namespace {
// A camera whose driver clamps white balance to 2800..6500 K without an error, as UVC
// cameras do with out-of-range values.
class ClampingCamera final : public hal::VideoSource {
 public:
  explicit ClampingCamera(hal::VideoSource& inner) : inner_(inner) {}
  hal::Result<std::vector<hal::VideoMode>> modes() override { return inner_.modes(); }
  hal::Status start(const hal::VideoConfig& c) override { return inner_.start(c); }
  hal::Result<hal::FrameView> next_frame(hal::TimePoint d) override { return inner_.next_frame(d); }
  void stop() override { inner_.stop(); }
  hal::Status set_control(hal::VideoControl c, std::int32_t v) override {
    if (c == hal::VideoControl::white_balance_temperature) v = std::clamp(v, 2800, 6500);
    return inner_.set_control(c, v);
  }
  hal::Result<std::int32_t> get_control(hal::VideoControl c) override {
    return inner_.get_control(c);
  }
  [[nodiscard]] hal::VideoStats stats() const override { return inner_.stats(); }
  [[nodiscard]] std::string describe() const override { return "clamping " + inner_.describe(); }

 private:
  hal::VideoSource& inner_;
};
}  // namespace

TEST_CASE("lock_colour_controls refuses a white balance the camera silently changed") {
  hal::ManualClock clock;
  hal::mock::MockVideoSource mock(clock, {}, nullptr);
  ClampingCamera cam(mock);
  REQUIRE(lock_colour_controls(cam, ColourLock{120, 4600}).ok());
  auto r = lock_colour_controls(cam, ColourLock{120, 9000});
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == hal::ErrorKind::protocol);
  CHECK_THAT(r.error().message, Catch::Contains("6500") && Catch::Contains("9000"));
}

TEST_CASE("mid_exposure adds half the exposure to the start-of-exposure stamp") {
  const hal::TimePoint soe{10s};
  CHECK(mid_exposure(soe, 150) == soe + 7500us);  // 15 ms exposure
}

TEST_CASE(
    "image_time believes the driver's timestamp-source flag only without a calibrated latency") {
  hal::FrameView f;
  f.timestamp = hal::TimePoint{10s};
  f.timestamp_source = hal::TimestampSource::start_of_exposure;
  CHECK(image_time(f, 10ms, std::nullopt) == hal::TimePoint{10s} + 5ms);
  f.timestamp_source = hal::TimestampSource::end_of_frame;  // the opposite correction
  CHECK(image_time(f, 10ms, std::nullopt) == hal::TimePoint{10s} - 5ms);
  // uvcvideo: SOE claimed, stamped 30 ms after mid-exposure (first USB payload): calibrated wins
  f.timestamp_source = hal::TimestampSource::start_of_exposure;
  CHECK(image_time(f, 10ms, hal::Duration{30ms}) == hal::TimePoint{10s} - 30ms);
}

TEST_CASE("decode_to_bgr decodes MJPEG and converts UYVY, corrupt JPEG is an error") {
  cv::Mat img(32, 64, CV_8UC3, cv::Scalar(40, 160, 220));
  std::vector<std::uint8_t> jpeg;
  REQUIRE(cv::imencode(".jpg", img, jpeg));
  hal::FrameView f;
  f.data = jpeg;
  f.format = PixelFormat::mjpeg;
  f.width = 64;
  f.height = 32;
  cv::Mat out;
  REQUIRE(decode_to_bgr(f, out).ok());
  CHECK(out.cols == 64);
  CHECK(std::abs(out.at<cv::Vec3b>(10, 10)[2] - 220) < 6);
  std::vector<std::uint8_t> junk(100, 7);
  f.data = junk;
  CHECK(decode_to_bgr(f, out).error().kind == hal::ErrorKind::protocol);
  std::vector<std::uint8_t> uyvy(64 * 32 * 2, 128);
  f = {};
  f.data = uyvy;
  f.format = PixelFormat::uyvy;
  f.width = 64;
  f.height = 32;
  f.stride = 128;
  REQUIRE(decode_to_bgr(f, out).ok());
  CHECK(out.type() == CV_8UC3);
}

TEST_CASE("decode_to_bgr refuses a short frame instead of decoding rows it does not have") {
  std::vector<std::uint8_t> uyvy(64 * 32 * 2, 128);
  hal::FrameView f;
  f.data = std::span<const std::uint8_t>(uyvy).first(64 * 2 * 20);  // 20 of 32 rows arrived
  f.format = PixelFormat::uyvy;
  f.width = 64;
  f.height = 32;
  f.stride = 128;
  f.sequence = 7;
  cv::Mat out;
  auto r = decode_to_bgr(f, out);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == hal::ErrorKind::protocol);
  CHECK_THAT(r.error().message, Catch::Contains("short frame 7"));
}

TEST_CASE("load_image_bgr names a missing or undecodable file") {
  CHECK_THAT(load_image_bgr("/nonexistent/frame.png").error().message,
             Catch::Contains("/nonexistent/frame.png"));
  CHECK(load_image_bgr(SWARMLOC_SOURCE_DIR "/CMakeLists.txt").error().kind ==
        hal::ErrorKind::invalid_argument);
}

namespace {
// Answers like qtcam's parsing expects a See3CAM_130 to.
std::vector<hal::mock::HidReport> see3cam_responder(std::span<const std::uint8_t> req) {
  hal::mock::HidReport r(64, 0);
  r[0] = req[0];
  if (req[0] == kReadFirmwareVersion) {
    r[1] = 2;
    r[2] = 3;
    r[3] = 0x01;
    r[4] = 0x02;
    r[5] = 0x30;
    r[6] = 0x39;
  } else if (req[0] == kGetUniqueId) {
    r[1] = 0xde;
    r[2] = 0xad;
    r[3] = 0xbe;
    r[4] = 0xef;
  }
  return {r};
}
}  // namespace

TEST_CASE("See3CAM firmware version and unique id over HID") {
  hal::mock::MockHidDevice hid(see3cam_responder, "see3cam-mock");
  See3Cam cam(hid, 50ms);
  auto fw = cam.firmware_version();
  REQUIRE(fw.ok());
  CHECK(fw->to_string() == "2.3.258.12345");
  CHECK(hid.written().at(0).size() == 64);
  CHECK(hid.written().at(0)[0] == kReadFirmwareVersion);
  auto id = cam.unique_id();
  REQUIRE(id.ok());
  CHECK(*id == 0xdeadbeefu);
}

TEST_CASE("See3CAM skips a stale reply and times out when the camera stays silent") {
  hal::mock::MockHidDevice hid(see3cam_responder);
  hal::mock::HidReport stale(64, 0);
  stale[0] = kCameraControl130;  // an old reply to a different command
  hid.queue_input(stale);
  See3Cam cam(hid, 50ms);
  REQUIRE(cam.firmware_version().ok());
  hid.drop_replies(1);
  auto r = cam.unique_id();
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == hal::ErrorKind::timeout);
  CHECK_THAT(r.error().message, Catch::Contains("0x41"));
  hid.disconnect();
  CHECK(cam.firmware_version().error().kind == hal::ErrorKind::disconnected);
}

namespace {
// A camera whose firmware takes `delay` to answer (busy reconfiguring the sensor), on the real
// clock as hidraw's read timeout is.
class SlowSee3Cam : public hal::HidDevice {
 public:
  explicit SlowSee3Cam(std::chrono::milliseconds delay) : delay_(delay) {}
  hal::Status write(std::span<const std::uint8_t> report) override {
    request_.assign(report.begin(), report.end());
    due_ = std::chrono::steady_clock::now() + delay_;
    return {};
  }
  hal::Result<std::size_t> read(std::span<std::uint8_t> report, hal::Duration timeout) override {
    const auto now = std::chrono::steady_clock::now();
    if (request_.empty() || now + timeout < due_) {
      std::this_thread::sleep_for(timeout);
      return hal::make_error(hal::ErrorKind::timeout, "no report");
    }
    std::this_thread::sleep_until(due_);
    const auto r = see3cam_responder(request_);
    request_.clear();
    std::copy(r[0].begin(), r[0].end(), report.begin());
    return r[0].size();
  }
  [[nodiscard]] std::string describe() const override { return "slow see3cam"; }

 private:
  std::chrono::milliseconds delay_;
  std::vector<std::uint8_t> request_;
  std::chrono::steady_clock::time_point due_{};
};
}  // namespace

TEST_CASE("See3CAM waits as long as e-con's application for a reply the firmware is slow with") {
  SlowSee3Cam hid(800ms);  // longer than a 500 ms wait, within qtcam's 2 s
  See3Cam cam(hid);
  auto id = cam.unique_id();
  INFO((id.ok() ? std::string() : id.error().message));
  REQUIRE(id.ok());
  CHECK(*id == 0xdeadbeefu);
}
