// V4L2 capture backend (uvcvideo: See3CAM_130, generic UVC cameras): mmap streaming with
// >= 3 buffers, poll + drain-to-newest, kernel monotonic timestamps, sequence-gap accounting.
// Every path that started streaming ends with STREAMOFF, munmap and REQBUFS(0). On unplug
// uvcvideo unregisters the node, and the next ioctl (re-queueing a buffer, VIDIOC_QBUF) fails
// with ENODEV; that maps to `disconnected` so the caller can reopen without restarting.
// A queue in error (videobuf2's q->error, set by vb2_queue_error) answers every VIDIOC_DQBUF
// with EIO and poll() with POLLERR until VIDIOC_STREAMOFF clears it: next_frame() then
// restarts streaming in place (STREAMOFF, every buffer queued again, STREAMON; counted as
// VideoStats::stream_restarts). Whether the node is still there decides between the two: a
// restart on an unplugged node fails with ENODEV, which is `disconnected`.
// Only the first bytesused bytes of a buffer are handed out: a short frame (fewer bytes than
// the format's rows) is counted as corrupt and skipped, never padded with a previous frame's rows.
//
// The system calls go through V4l2Sys so tests can put a fake driver underneath; the default
// is the real kernel.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "swarmloc/hal/video.hpp"

struct pollfd;
struct v4l2_buffer;

namespace swarmloc::hal::sys {

struct V4l2Sys {
  virtual ~V4l2Sys() = default;
  virtual int open(const char* path, int flags) = 0;
  virtual int close(int fd) = 0;
  virtual int ioctl(int fd, unsigned long request, void* arg) = 0;   // returns -1 + errno
  virtual void* mmap(std::size_t length, int fd, off_t offset) = 0;  // MAP_FAILED on error
  virtual int munmap(void* addr, std::size_t length) = 0;
  virtual int poll(pollfd* fds, unsigned nfds, int timeout_ms) = 0;
};
// The kernel.
V4l2Sys& kernel_v4l2();

// V4L2 fourcc <-> swarmloc pixel format (0 / nullopt when not one of ours).
std::uint32_t to_fourcc(PixelFormat f) noexcept;
bool from_fourcc(std::uint32_t fourcc, PixelFormat& out) noexcept;

struct V4l2DeviceInfo {
  std::string path;
  std::string card;    // VIDIOC_QUERYCAP card name, e.g. "See3CAM_130"
  std::string driver;  // "uvcvideo"
  std::string bus_info;
};

class V4l2VideoSource final : public VideoSource {
 public:
  // Opens `path` (O_RDWR | O_NONBLOCK) and checks it is a streaming capture device.
  static Result<std::unique_ptr<V4l2VideoSource>> open(const std::string& path,
                                                       V4l2Sys& sys = kernel_v4l2());
  ~V4l2VideoSource() override;
  V4l2VideoSource(const V4l2VideoSource&) = delete;
  V4l2VideoSource& operator=(const V4l2VideoSource&) = delete;

  Result<std::vector<VideoMode>> modes() override;
  Status start(const VideoConfig& config) override;
  Result<FrameView> next_frame(TimePoint deadline) override;
  void stop() override;
  Status set_control(VideoControl control, std::int32_t value) override;
  Result<std::int32_t> get_control(VideoControl control) override;
  [[nodiscard]] VideoStats stats() const override { return stats_; }
  [[nodiscard]] std::string describe() const override;
  [[nodiscard]] const V4l2DeviceInfo& info() const { return info_; }
  // The frame interval the driver accepted (VIDIOC_G_PARM after S_PARM), or its own when it has
  // no S_PARM (interval_from_driver()).
  [[nodiscard]] FrameInterval interval() const { return interval_; }
  [[nodiscard]] bool interval_from_driver() const { return interval_kept_; }
  // Whether the driver flagged the last frame's timestamp start-of-exposure rather than end of
  // frame (uvcvideo always does, as a constant: FrameView::timestamp_source).
  [[nodiscard]] bool timestamps_start_of_exposure() const { return soe_; }

 private:
  V4l2VideoSource(V4l2Sys& sys, int fd, V4l2DeviceInfo info);
  Status xioctl(unsigned long request, void* arg, const char* name);
  void release_buffers();
  Status restart_stream();
  Error fail(const char* what, int err);
  // start()'s steps: S_FMT, then S_PARM/G_PARM, then REQBUFS + mmap + QBUF of every buffer
  // (released again when one fails).
  Status set_format(const VideoConfig& config);
  Status set_interval(const VideoConfig& config);
  Status map_buffers(const VideoConfig& config);
  // next_frame()'s steps: the previous frame's buffer back to the driver, then the drain.
  Status requeue_held(bool& restarted);
  Status drain(bool restarted, v4l2_buffer& newest, bool& got, bool& queue_error,
               std::uint32_t& lost);

  struct Buffer {
    void* addr = nullptr;
    std::size_t length = 0;
  };
  V4l2Sys& sys_;
  int fd_ = -1;
  V4l2DeviceInfo info_;
  std::vector<Buffer> buffers_;
  bool streaming_ = false;
  VideoConfig config_{};
  std::uint32_t stride_ = 0;
  std::uint32_t min_bytes_ = 0;  // bytes of a whole uncompressed frame; 0 for MJPEG
  FrameInterval interval_{};
  bool interval_kept_ = false;
  int held_ = -1;  // buffer index lent out with the last FrameView, queued back on next call
  bool have_sequence_ = false;
  std::uint32_t last_sequence_ = 0;
  bool soe_ = false;
  VideoStats stats_{};
};

// /dev/video* nodes that are capture devices, with their names.
Result<std::vector<V4l2DeviceInfo>> list_v4l2_devices(V4l2Sys& sys = kernel_v4l2());

}  // namespace swarmloc::hal::sys
