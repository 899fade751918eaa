// One open of a video device that outlives it: every call goes to the device, and the stats
// count from this open, as a freshly opened V4L2 source's do. What a camera::CameraSession's
// factory hands out when the device is an object rather than a /dev/video node: the
// simulator's camera, a mock camera in a test.
#pragma once

#include "swarmloc/hal/video.hpp"

namespace swarmloc::hal {

class BorrowedVideoSource final : public VideoSource {
 public:
  explicit BorrowedVideoSource(VideoSource& device) : device_(device), at_open_(device.stats()) {}
  Result<std::vector<VideoMode>> modes() override { return device_.modes(); }
  Status start(const VideoConfig& config) override { return device_.start(config); }
  Result<FrameView> next_frame(TimePoint deadline) override { return device_.next_frame(deadline); }
  void stop() override { device_.stop(); }
  Status set_control(VideoControl c, std::int32_t v) override { return device_.set_control(c, v); }
  Result<std::int32_t> get_control(VideoControl c) override { return device_.get_control(c); }
  [[nodiscard]] VideoStats stats() const override { return device_.stats() - at_open_; }
  [[nodiscard]] std::string describe() const override { return device_.describe(); }

 private:
  VideoSource& device_;
  VideoStats at_open_;
};

}  // namespace swarmloc::hal
