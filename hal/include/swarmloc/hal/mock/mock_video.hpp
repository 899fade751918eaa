// A VideoSource double: frames come at the configured interval on the given Clock (a
// ManualClock makes capture deterministic) and are produced by a callback that writes an
// already-decoded image (hal has no image codecs: devices/camera loads files, core/vision
// renders scenes). Behaves like the V4L2 backend: only the newest frame is handed out, older
// ones count as skipped_stale; injected losses show up as sequence gaps; a disconnect fails
// every call with `disconnected` until reconnect(). Two faults of a stream that stops without an
// unplug: a queue error (videobuf2's q->error: EIO from every VIDIOC_DQBUF until STREAMOFF),
// which the source clears itself by restarting streaming in place, as V4l2VideoSource does
// (counted in VideoStats::stream_restarts); and a stall (uvcvideo after a transfer error other
// than an unplug: the queue is cancelled without the disconnect flag and no URB is resubmitted),
// which times out at every deadline until the device is stopped and started again.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <vector>

#include "swarmloc/hal/video.hpp"

namespace swarmloc::hal::mock {

struct MockFrame {
  std::vector<std::uint8_t> data;  // resized by the generator as needed; reused between frames
  std::uint32_t stride = 0;
};

// Writes frame number `sequence` (captured at `t`) for `config` into `out`.
using FrameGenerator =
    std::function<Status(std::uint32_t sequence, TimePoint t, const VideoConfig& config, MockFrame& out)>;

class MockVideoSource final : public VideoSource {
 public:
  MockVideoSource(Clock& clock, std::vector<VideoMode> modes, FrameGenerator generator,
                  std::string name = "mock-video");

  Result<std::vector<VideoMode>> modes() override;
  Status start(const VideoConfig& config) override;
  Result<FrameView> next_frame(TimePoint deadline) override;
  void stop() override;
  Status set_control(VideoControl control, std::int32_t value) override;
  Result<std::int32_t> get_control(VideoControl control) override;
  [[nodiscard]] VideoStats stats() const override;
  [[nodiscard]] std::string describe() const override { return name_; }

  // --- test face ---
  void drop_next(std::uint32_t frames);  // the next frames are lost (driver had no buffer)
  void disconnect();                     // unplugged: everything fails with `disconnected`
  void reconnect();                      // plugged back in: stopped, start() works again
  void queue_error();                    // the next DQBUF fails with EIO: a stream restart clears it
  void stall();                          // no more frames until stop() and start()
  [[nodiscard]] bool streaming() const;
  [[nodiscard]] int start_count() const;
  // Controls the device does not know fail with `unsupported`.
  void set_supported_controls(std::vector<VideoControl> controls);

 private:
  Clock& clock_;
  std::vector<VideoMode> modes_;
  FrameGenerator generator_;
  std::string name_;
  mutable std::mutex mutex_;
  VideoConfig config_{};
  bool streaming_ = false;
  bool disconnected_ = false;
  bool queue_error_ = false;
  bool stalled_ = false;
  int starts_ = 0;
  void restart_stream_locked();  // STREAMOFF + re-queue + STREAMON: a fresh start time and sequence
  TimePoint start_time_{};
  Duration interval_{};
  std::int64_t delivered_ = 0;  // index of the last frame handed out (0 = none)
  std::uint32_t drop_pending_ = 0;
  std::vector<std::int64_t> dropped_indices_;
  std::uint32_t last_sequence_ = 0;
  bool have_sequence_ = false;
  MockFrame frame_;
  VideoStats stats_{};
  std::map<VideoControl, std::int32_t> controls_;
};

}  // namespace swarmloc::hal::mock
