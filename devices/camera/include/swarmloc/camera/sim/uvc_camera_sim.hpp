// The camera twin: a UVC camera (the See3CAM_130's uncompressed UYVY mode at 30 fps, §3.2.1)
// as the V4L2 source sees it, on hal::mock::MockVideoSource.
// Bus face (hal::VideoSource): one mode, the UVC controls (auto modes on at power-up; the
// exposure set is the exposure the frames are timed with), newest-frame draining. A frame is
// exposed around its mid-exposure instant on a 30 fps grid from STREAMON; it is stamped and
// handed out the way uvcvideo does it: at the host's time when its first USB payload arrives,
// the end of exposure plus the camera's latency later (per frame: latency_ms + N(0, jitter_ms²)),
// while the buffer claims V4L2_BUF_FLAG_TSTAMP_SRC_SOE. A consumer learns that offset only from
// calibration.
// Test face: lost frames, unplug / replug, a capture queue error, a stall, and the true stamp
// delay of each frame.
// It knows nothing of what it looks at: the generator draws the image of a frame's
// mid-exposure instant (the world simulator passes its render).
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "swarmloc/hal/mock/mock_video.hpp"
#include "swarmloc/hal/video.hpp"

namespace swarmloc::camera::sim {

class UvcCameraSim final : public hal::VideoSource {
 public:
  struct Timing {
    double exposure_ms = 10.0;
    double latency_ms = 25.0;
    double latency_jitter_ms = 2.0;
  };
  // `generator` gets each frame's index since STREAMON and its mid-exposure instant. `seed`
  // draws the latency jitter.
  UvcCameraSim(hal::Clock& clock, std::uint32_t width, std::uint32_t height,
               hal::mock::FrameGenerator generator, Timing timing, std::uint64_t seed,
               std::string name = "sim:camera");
  UvcCameraSim(const UvcCameraSim&) = delete;
  UvcCameraSim& operator=(const UvcCameraSim&) = delete;

  // --- bus face ---
  hal::Result<std::vector<hal::VideoMode>> modes() override { return mock_.modes(); }
  hal::Status start(const hal::VideoConfig& config) override { return mock_.start(config); }
  hal::Result<hal::FrameView> next_frame(hal::TimePoint deadline) override {
    return mock_.next_frame(deadline);
  }
  void stop() override { mock_.stop(); }
  hal::Status set_control(hal::VideoControl control, std::int32_t value) override;
  hal::Result<std::int32_t> get_control(hal::VideoControl control) override {
    return mock_.get_control(control);
  }
  [[nodiscard]] hal::VideoStats stats() const override { return mock_.stats(); }
  [[nodiscard]] std::string describe() const override { return mock_.describe(); }

  // --- test face (hal::mock::MockVideoSource's) ---
  void drop_next(std::uint32_t frames) { mock_.drop_next(frames); }
  void disconnect() { mock_.disconnect(); }
  void reconnect() { mock_.reconnect(); }
  [[nodiscard]] bool disconnected() const { return mock_.disconnected(); }
  // STREAMOFF, every buffer queued again, STREAMON: sequence numbers from 0, the first new
  // frame one exposure and latency after the restart.
  void queue_error() { mock_.queue_error(); }
  void stall() { mock_.stall(); }
  [[nodiscard]] bool stalled() const { return mock_.stalled(); }
  // The truth the stamp is late by, stamp − mid-exposure, of frame `index` (exposure/2 + that
  // frame's latency) and on average.
  [[nodiscard]] hal::Duration stamp_delay(std::int64_t index) const;
  [[nodiscard]] double mean_stamp_delay_ms() const { return exposure_ms_ / 2 + timing_.latency_ms; }

 private:
  Timing timing_;
  std::atomic<double> exposure_ms_;  // set by the exposure control, read while a frame is timed
  std::uint64_t seed_;
  hal::mock::MockVideoSource mock_;
};

}  // namespace swarmloc::camera::sim
