// A video source (V4L2 camera, or a mock serving rendered/loaded frames).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::hal {

enum class PixelFormat : std::uint8_t { yuyv, uyvy, mjpeg, bgr24, gray8 };
std::string_view to_string(PixelFormat f) noexcept;

struct FrameInterval {
  std::uint32_t numerator = 1;  // seconds per frame = numerator / denominator
  std::uint32_t denominator = 30;
  [[nodiscard]] double fps() const { return numerator ? double(denominator) / numerator : 0.0; }
};

struct VideoMode {
  PixelFormat format = PixelFormat::yuyv;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::vector<FrameInterval> intervals;
};

struct VideoConfig {
  PixelFormat format = PixelFormat::uyvy;
  std::uint32_t width = 1920;
  std::uint32_t height = 1080;
  FrameInterval interval{1, 30};
  std::uint32_t buffer_count = 4;  // >= 3 so the driver always has one to fill
};

// Which instant of a frame the driver says its timestamp is (V4L2_BUF_FLAG_TSTAMP_SRC_*).
// What a driver claims, not a measurement: uvcvideo sets start_of_exposure as a constant for
// every queue (uvc_queue_init) while its stamp is the host's time at the frame's first USB
// payload (uvc_video_decode_start), an exposure plus the camera's latency after the start.
enum class TimestampSource : std::uint8_t { start_of_exposure, end_of_frame };
std::string_view to_string(TimestampSource s) noexcept;

// A frame borrowed from the source: valid until the next next_frame() or stop().
struct FrameView {
  std::span<const std::uint8_t> data;
  PixelFormat format = PixelFormat::yuyv;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t stride = 0;  // bytes per row (0 for compressed formats)
  TimePoint timestamp{};     // kernel monotonic time (uvcvideo: first USB payload received)
  TimestampSource timestamp_source = TimestampSource::start_of_exposure;  // the driver's claim
  std::uint32_t sequence = 0;                                             // driver sequence number
  std::uint32_t dropped_before = 0;  // frames lost since the previous frame handed out
};

enum class VideoControl : std::uint8_t {
  auto_exposure,              // 0 = manual, 1 = auto
  exposure_absolute,          // 100 µs units (V4L2_CID_EXPOSURE_ABSOLUTE)
  auto_white_balance,         // 0 / 1
  white_balance_temperature,  // kelvin
  gain,
  brightness,
};

struct VideoStats {
  std::uint64_t frames = 0;
  std::uint64_t dropped = 0;  // from sequence gaps: frames the driver never delivered
  std::uint64_t corrupt = 0;  // delivered but unusable: V4L2_BUF_FLAG_ERROR or short (bytesused)
  std::uint64_t skipped_stale = 0;  // queued frames drained unprocessed in favour of a newer one
  // The queue went into error (VIDIOC_DQBUF: EIO) and streaming was restarted in place:
  // VIDIOC_STREAMOFF, every buffer queued again, VIDIOC_STREAMON.
  std::uint64_t stream_restarts = 0;
  // The device delivered nothing for camera.reopen_after_timeouts deadlines in a row and was
  // closed and opened again (counted by camera::CameraSession; a source alone reports 0).
  std::uint64_t timeout_reopens = 0;

  // Counter arithmetic: a session adds up the sources it closed; a source opened on a device
  // that outlives it counts from its open.
  VideoStats& operator+=(const VideoStats& o) noexcept {
    frames += o.frames;
    dropped += o.dropped;
    corrupt += o.corrupt;
    skipped_stale += o.skipped_stale;
    stream_restarts += o.stream_restarts;
    timeout_reopens += o.timeout_reopens;
    return *this;
  }
  friend VideoStats operator-(VideoStats a, const VideoStats& b) noexcept {
    a.frames -= b.frames;
    a.dropped -= b.dropped;
    a.corrupt -= b.corrupt;
    a.skipped_stale -= b.skipped_stale;
    a.stream_restarts -= b.stream_restarts;
    a.timeout_reopens -= b.timeout_reopens;
    return a;
  }
};

class VideoSource {
 public:
  virtual ~VideoSource() = default;
  // Every format × size × interval the device offers (enumerated, never assumed).
  virtual Result<std::vector<VideoMode>> modes() = 0;
  virtual Status start(const VideoConfig& config) = 0;
  // The newest frame available before `deadline`: older queued frames are drained and
  // counted as skipped_stale, so a slow consumer never processes a stale frame.
  virtual Result<FrameView> next_frame(TimePoint deadline) = 0;
  virtual void stop() = 0;
  virtual Status set_control(VideoControl control, std::int32_t value) = 0;
  virtual Result<std::int32_t> get_control(VideoControl control) = 0;
  [[nodiscard]] virtual VideoStats stats() const = 0;
  [[nodiscard]] virtual std::string describe() const = 0;
};

}  // namespace swarmloc::hal
