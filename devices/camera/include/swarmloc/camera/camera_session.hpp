// A camera that survives being unplugged: opens through a factory, enumerates the modes, picks
// one, locks the colour controls and streams; when a call reports `disconnected` (ENODEV) it
// drops the device and reopens it on later calls (at most every reopen_interval) without the
// process restarting. A camera that stops delivering without an unplug (uvcvideo after a USB
// transfer error: the queue cancelled without the disconnect flag, no URB resubmitted, so
// nothing but timeouts follow) is closed and reopened after reopen_after_timeouts deadlines
// in a row without a frame. (A videobuf2 queue error, EIO, is restarted in place by the V4L2
// source and never reaches the session.) Frames come out stamped at mid-exposure.
#pragma once

#include <functional>
#include <memory>
#include <optional>

#include "swarmloc/camera/camera.hpp"
#include "swarmloc/hal/clock.hpp"

namespace swarmloc::camera {

using VideoFactory = std::function<hal::Result<std::unique_ptr<hal::VideoSource>>()>;

struct SessionConfig {
  ModeRequest mode{};
  std::optional<ColourLock> colour_lock = ColourLock{};  // nullopt: leave the camera's auto modes
  // Move each stamp to mid-exposure (image_time): by `latency` (stamp − mid-exposure, from
  // `swarmloc camera latency`) when given, else by what the frame's timestamp-source flag claims.
  bool stamp_mid_exposure = true;
  std::optional<hal::Duration> latency;
  std::uint32_t buffer_count = 4;
  hal::Duration reopen_interval = std::chrono::seconds(1);
  int reopen_after_timeouts = 5;  // consecutive next_frame timeouts before a reopen; 0: never
};

class CameraSession {
 public:
  CameraSession(VideoFactory factory, SessionConfig config, hal::Clock& clock);
  ~CameraSession();

  // Opens and starts the camera (also called implicitly by next_frame after an unplug).
  hal::Status open();
  // The newest frame, timestamp moved to mid-exposure. While unplugged: `disconnected` errors,
  // and a reopen attempt whenever reopen_interval has passed. The timeout that completes
  // reopen_after_timeouts in a row is still returned, with the device reopened behind it.
  hal::Result<hal::FrameView> next_frame(hal::TimePoint deadline);
  void close();

  [[nodiscard]] bool is_open() const { return source_ != nullptr; }
  [[nodiscard]] const hal::VideoConfig& video_config() const { return video_; }
  [[nodiscard]] const std::vector<hal::VideoMode>& modes() const { return modes_; }
  [[nodiscard]] int reconnects() const { return reconnects_; }  // reopens after an unplug
  // VideoStats of every source opened so far, with timeout_reopens counted by the session.
  [[nodiscard]] hal::VideoStats stats() const;

 private:
  VideoFactory factory_;
  SessionConfig config_;
  hal::Clock& clock_;
  std::unique_ptr<hal::VideoSource> source_;
  std::vector<hal::VideoMode> modes_;
  hal::VideoConfig video_{};
  std::int32_t exposure_100us_ = 0;
  std::optional<hal::TimePoint> last_attempt_;
  bool ever_opened_ = false;
  int reconnects_ = 0;
  int timeouts_in_a_row_ = 0;
  std::uint64_t timeout_reopens_ = 0;
  hal::VideoStats carried_{};  // stats of sources closed (unplugs, reopens)
  hal::Status start_source();
};

}  // namespace swarmloc::camera
