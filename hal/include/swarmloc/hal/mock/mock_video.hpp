// A VideoSource double: frames come at the configured interval on the given Clock (a
// ManualClock makes capture deterministic) and are produced by a callback that writes an
// already-decoded image (hal has no image codecs: devices/camera loads files, the simulator
// renders its world). Behaves like the V4L2 backend: only the newest frame that has reached
// the host is handed out, older ones count as skipped_stale; a lost frame uses up its sequence
// number (VideoStats::dropped, FrameView::dropped_before); a disconnect fails every call with
// `disconnected` until reconnect(). A frame may reach the host some time after its capture
// (FrameTiming: a UVC camera's exposure and USB latency) and is stamped then. Two faults of a
// stream that stops without an unplug: a queue error (videobuf2's q->error: EIO from every
// VIDIOC_DQBUF until STREAMOFF), which the source clears itself by restarting streaming in
// place, as V4l2VideoSource does (counted in VideoStats::stream_restarts); and a stall
// (uvcvideo after a transfer error other than an unplug: the queue is cancelled without the
// disconnect flag and no URB is resubmitted), which times out at every deadline until the
// device is stopped and started again.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "swarmloc/hal/video.hpp"

namespace swarmloc::hal::mock {

struct MockFrame {
  std::vector<std::uint8_t> data;  // resized by the generator as needed; reused between frames
  std::uint32_t stride = 0;
};

// Writes frame number `sequence` (captured at `t`) for `config` into `out`.
using FrameGenerator = std::function<Status(std::uint32_t sequence, TimePoint t,
                                            const VideoConfig& config, MockFrame& out)>;

// When frame `index` (0, 1, ... from STREAMON) is captured and when the host has it. It is
// captured at STREAMON + (index + first_capture) x interval and reaches the host, stamped
// with that instant, arrival_delay(index) later (never earlier than its capture).
struct FrameTiming {
  std::int64_t first_capture = 1;                             // in intervals after STREAMON
  std::function<Duration(std::int64_t index)> arrival_delay;  // empty: at its capture
  TimestampSource timestamp_source = TimestampSource::start_of_exposure;  // what the driver claims
};

class MockVideoSource final : public VideoSource {
 public:
  MockVideoSource(Clock& clock, std::vector<VideoMode> modes, FrameGenerator generator,
                  std::string name = "mock-video", FrameTiming timing = {});

  Result<std::vector<VideoMode>> modes() override;
  Status start(const VideoConfig& config) override;
  Result<FrameView> next_frame(TimePoint deadline) override;
  void stop() override;
  Status set_control(VideoControl control, std::int32_t value) override;
  Result<std::int32_t> get_control(VideoControl control) override;
  [[nodiscard]] VideoStats stats() const override;
  [[nodiscard]] std::string describe() const override { return name_; }

  // --- test face ---
  // The next frames the host would be handed are lost on the way (no free buffer, USB
  // bandwidth): their sequence numbers are used up and the host waits for the following one.
  void drop_next(std::uint32_t frames);
  void disconnect();   // unplugged: everything fails with `disconnected`
  void reconnect();    // plugged back in: stopped, start() works again
  void queue_error();  // the next DQBUF fails with EIO: a stream restart clears it
  void stall();        // no more frames until stop() and start()
  [[nodiscard]] bool disconnected() const;
  [[nodiscard]] bool stalled() const;
  [[nodiscard]] bool streaming() const;
  [[nodiscard]] int start_count() const;
  // Controls the device does not know fail with `unsupported`.
  void set_supported_controls(std::vector<VideoControl> controls);

 private:
  void restart_stream_locked();  // STREAMOFF + re-queue + STREAMON: a fresh start time and sequence
  [[nodiscard]] TimePoint capture_locked(std::int64_t index) const;
  [[nodiscard]] TimePoint arrival_locked(std::int64_t index) const;
  [[nodiscard]] std::int64_t newest_arrived_locked(TimePoint now) const;
  Result<FrameView> deliver_locked(std::int64_t index, std::uint32_t lost);
  Result<FrameView> wait_out(std::unique_lock<std::mutex>& lock, TimePoint now, TimePoint deadline);

  Clock& clock_;
  std::vector<VideoMode> modes_;
  FrameGenerator generator_;
  std::string name_;
  FrameTiming timing_;
  mutable std::mutex mutex_;
  VideoConfig config_{};
  bool streaming_ = false;
  bool disconnected_ = false;
  bool queue_error_ = false;
  bool stalled_ = false;
  int starts_ = 0;
  TimePoint start_time_{};
  Duration interval_{};
  std::int64_t last_index_ = -1;  // the last frame handed out or lost (-1: none this stream)
  std::uint32_t drop_pending_ = 0;
  MockFrame frame_;
  VideoStats stats_{};
  std::map<VideoControl, std::int32_t> controls_;
};

}  // namespace swarmloc::hal::mock
