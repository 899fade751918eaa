#include "camera_source.hpp"

#include <memory>

#include "swarmloc/hal/borrowed_video.hpp"
#include "swarmloc/hal/linux/v4l2_video.hpp"
#include "swarmloc/harness/bench.hpp"

namespace swarmloc::app {

namespace {

// One open of the bench's camera that keeps the bench alive: a tool may drop the factory
// (and a session its source) in either order.
class BenchCamera final : public hal::VideoSource {
 public:
  explicit BenchCamera(std::shared_ptr<harness::BenchDevices> bench)
      : bench_(std::move(bench)), open_(bench_->devices().camera()) {}
  hal::Result<std::vector<hal::VideoMode>> modes() override { return open_.modes(); }
  hal::Status start(const hal::VideoConfig& config) override { return open_.start(config); }
  hal::Result<hal::FrameView> next_frame(hal::TimePoint deadline) override {
    return open_.next_frame(deadline);
  }
  void stop() override { open_.stop(); }
  hal::Status set_control(hal::VideoControl c, std::int32_t v) override {
    return open_.set_control(c, v);
  }
  hal::Result<std::int32_t> get_control(hal::VideoControl c) override {
    return open_.get_control(c);
  }
  [[nodiscard]] hal::VideoStats stats() const override { return open_.stats(); }
  [[nodiscard]] std::string describe() const override { return open_.describe(); }

 private:
  std::shared_ptr<harness::BenchDevices> bench_;
  hal::BorrowedVideoSource open_;
};

}  // namespace

bool is_sim_camera(std::string_view device) {
  return device.substr(0, kSimCamera.size()) == kSimCamera;
}

camera::VideoFactory camera_factory(const std::string& device,
                                    const vision::LandmarkColours& colours, std::uint32_t width,
                                    std::uint32_t height) {
  if (!is_sim_camera(device))
    return [device]() -> hal::Result<std::unique_ptr<hal::VideoSource>> {
      SWARMLOC_TRY_ASSIGN(auto s, hal::sys::V4l2VideoSource::open(device));
      return std::unique_ptr<hal::VideoSource>(std::move(s));
    };
  // Shared by the factory's copies (a session keeps one): one bench, however often it opens.
  auto bench = std::make_shared<std::shared_ptr<harness::BenchDevices>>();
  return
      [device, colours, width, height, bench]() -> hal::Result<std::unique_ptr<hal::VideoSource>> {
        if (device != kSimCamera)
          return hal::make_error(
              hal::ErrorKind::invalid_argument,
              "--device '" + device + "': the simulated camera is spelled sim: (no parameters)");
        if (!*bench) {
          SWARMLOC_TRY_ASSIGN(*bench, harness::BenchDevices::for_camera(
                                          colours, width, height, hal::SystemClock::instance()));
        }
        return std::unique_ptr<hal::VideoSource>(std::make_unique<BenchCamera>(*bench));
      };
}

}  // namespace swarmloc::app
