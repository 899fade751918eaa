#include "swarmloc/hal/linux/v4l2_video.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

namespace swarmloc::hal::sys {

namespace {

class KernelV4l2 final : public V4l2Sys {
 public:
  int open(const char* path, int flags) override { return ::open(path, flags | O_CLOEXEC); }
  int close(int fd) override { return ::close(fd); }
  int ioctl(int fd, unsigned long request, void* arg) override {
    int r;
    do r = ::ioctl(fd, request, arg);
    while (r == -1 && errno == EINTR);
    return r;
  }
  void* mmap(std::size_t length, int fd, off_t offset) override {
    return ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, offset);
  }
  int munmap(void* addr, std::size_t length) override { return ::munmap(addr, length); }
  int poll(pollfd* fds, unsigned nfds, int timeout_ms) override {
    return ::poll(fds, nfds, timeout_ms);
  }
};

std::string cstr(const std::uint8_t* s, std::size_t n) {
  return std::string(reinterpret_cast<const char*>(s),
                     strnlen(reinterpret_cast<const char*>(s), n));
}

std::uint32_t control_id(VideoControl c) {
  switch (c) {
    case VideoControl::auto_exposure:
      return V4L2_CID_EXPOSURE_AUTO;
    case VideoControl::exposure_absolute:
      return V4L2_CID_EXPOSURE_ABSOLUTE;
    case VideoControl::auto_white_balance:
      return V4L2_CID_AUTO_WHITE_BALANCE;
    case VideoControl::white_balance_temperature:
      return V4L2_CID_WHITE_BALANCE_TEMPERATURE;
    case VideoControl::gain:
      return V4L2_CID_GAIN;
    case VideoControl::brightness:
      return V4L2_CID_BRIGHTNESS;
  }
  return 0;
}

Result<V4l2DeviceInfo> query(V4l2Sys& sys, int fd, const std::string& path) {
  v4l2_capability cap{};
  if (sys.ioctl(fd, VIDIOC_QUERYCAP, &cap) == -1)
    return errno_error(path + ": VIDIOC_QUERYCAP (not a V4L2 device?)", errno);
  const std::uint32_t caps =
      (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  V4l2DeviceInfo info{path, cstr(cap.card, sizeof cap.card), cstr(cap.driver, sizeof cap.driver),
                      cstr(cap.bus_info, sizeof cap.bus_info)};
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE))
    return make_error(ErrorKind::unsupported,
                      path + " (" + info.card + ") is not a video capture node");
  if (!(caps & V4L2_CAP_STREAMING))
    return make_error(ErrorKind::unsupported,
                      path + " (" + info.card + ") cannot stream (no mmap I/O)");
  return info;
}

}  // namespace

V4l2Sys& kernel_v4l2() {
  static KernelV4l2 k;
  return k;
}

std::uint32_t to_fourcc(PixelFormat f) noexcept {
  switch (f) {
    case PixelFormat::yuyv:
      return V4L2_PIX_FMT_YUYV;
    case PixelFormat::uyvy:
      return V4L2_PIX_FMT_UYVY;
    case PixelFormat::mjpeg:
      return V4L2_PIX_FMT_MJPEG;
    case PixelFormat::bgr24:
      return V4L2_PIX_FMT_BGR24;
    case PixelFormat::gray8:
      return V4L2_PIX_FMT_GREY;
  }
  return 0;
}

bool from_fourcc(std::uint32_t fourcc, PixelFormat& out) noexcept {
  for (auto f : {PixelFormat::yuyv, PixelFormat::uyvy, PixelFormat::mjpeg, PixelFormat::bgr24,
                 PixelFormat::gray8})
    if (to_fourcc(f) == fourcc) {
      out = f;
      return true;
    }
  return false;
}

V4l2VideoSource::V4l2VideoSource(V4l2Sys& sys, int fd, V4l2DeviceInfo info)
    : sys_(sys), fd_(fd), info_(std::move(info)) {}

V4l2VideoSource::~V4l2VideoSource() {
  release_buffers();
  if (fd_ >= 0) sys_.close(fd_);
}

Result<std::unique_ptr<V4l2VideoSource>> V4l2VideoSource::open(const std::string& path,
                                                               V4l2Sys& sys) {
  const int fd = sys.open(path.c_str(), O_RDWR | O_NONBLOCK);
  if (fd < 0) return errno_error("open " + path, errno);
  auto info = query(sys, fd, path);
  if (!info) {
    sys.close(fd);
    return std::move(info).error();
  }
  return std::unique_ptr<V4l2VideoSource>(new V4l2VideoSource(sys, fd, std::move(*info)));
}

std::string V4l2VideoSource::describe() const {
  std::string s = info_.path + " (" + info_.card + ", " + info_.driver + ")";
  if (streaming_) {
    char fps[32];
    std::snprintf(fps, sizeof fps, "%.2f", interval_.fps());
    s += std::string(", ") + fps + " fps" +
         (interval_kept_ ? " (the driver's rate: no VIDIOC_S_PARM)" : "");
  }
  return s;
}

Error V4l2VideoSource::fail(const char* what, int err) {
  return errno_error(info_.path + ": " + what, err);
}

Status V4l2VideoSource::xioctl(unsigned long request, void* arg, const char* name) {
  if (sys_.ioctl(fd_, request, arg) == -1) return fail(name, errno);
  return {};
}

Result<std::vector<VideoMode>> V4l2VideoSource::modes() {
  std::vector<VideoMode> out;
  for (std::uint32_t i = 0;; ++i) {
    v4l2_fmtdesc fd{};
    fd.index = i;
    fd.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (sys_.ioctl(fd_, VIDIOC_ENUM_FMT, &fd) == -1) {
      if (errno == EINVAL) break;  // end of the list
      return fail("VIDIOC_ENUM_FMT", errno);
    }
    PixelFormat pf;
    if (!from_fourcc(fd.pixelformat, pf)) continue;  // a format swarmloc cannot use
    for (std::uint32_t j = 0;; ++j) {
      v4l2_frmsizeenum fs{};
      fs.index = j;
      fs.pixel_format = fd.pixelformat;
      if (sys_.ioctl(fd_, VIDIOC_ENUM_FRAMESIZES, &fs) == -1) {
        if (errno == EINVAL) break;
        return fail("VIDIOC_ENUM_FRAMESIZES", errno);
      }
      VideoMode m;
      m.format = pf;
      if (fs.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
        m.width = fs.discrete.width;
        m.height = fs.discrete.height;
      } else {  // stepwise/continuous: offer the largest size
        m.width = fs.stepwise.max_width;
        m.height = fs.stepwise.max_height;
      }
      for (std::uint32_t k = 0;; ++k) {
        v4l2_frmivalenum fi{};
        fi.index = k;
        fi.pixel_format = fd.pixelformat;
        fi.width = m.width;
        fi.height = m.height;
        if (sys_.ioctl(fd_, VIDIOC_ENUM_FRAMEINTERVALS, &fi) == -1) {
          if (errno == EINVAL) break;
          return fail("VIDIOC_ENUM_FRAMEINTERVALS", errno);
        }
        if (fi.type == V4L2_FRMIVAL_TYPE_DISCRETE) {
          m.intervals.push_back({fi.discrete.numerator, fi.discrete.denominator});
        } else {
          m.intervals.push_back({fi.stepwise.min.numerator, fi.stepwise.min.denominator});
          break;
        }
      }
      out.push_back(std::move(m));
      if (fs.type != V4L2_FRMSIZE_TYPE_DISCRETE) break;
    }
  }
  return out;
}

Status V4l2VideoSource::set_format(const VideoConfig& config) {
  const std::uint32_t fourcc = to_fourcc(config.format);
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = config.width;
  fmt.fmt.pix.height = config.height;
  fmt.fmt.pix.pixelformat = fourcc;
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  SWARMLOC_TRY(xioctl(VIDIOC_S_FMT, &fmt, "VIDIOC_S_FMT"));
  if (fmt.fmt.pix.pixelformat != fourcc || fmt.fmt.pix.width != config.width ||
      fmt.fmt.pix.height != config.height)
    return make_error(
        ErrorKind::unsupported,
        info_.path + ": driver changed the requested " + std::string(to_string(config.format)) +
            " " + std::to_string(config.width) + "x" + std::to_string(config.height) + " to " +
            std::to_string(fmt.fmt.pix.width) + "x" + std::to_string(fmt.fmt.pix.height));
  stride_ = config.format == PixelFormat::mjpeg ? 0 : fmt.fmt.pix.bytesperline;
  min_bytes_ =
      config.format == PixelFormat::mjpeg ? 0 : fmt.fmt.pix.bytesperline * fmt.fmt.pix.height;
  return {};
}

Status V4l2VideoSource::set_interval(const VideoConfig& config) {
  // S_PARM is optional for a capture driver (ENOTTY) and some refuse it (EINVAL): then the
  // driver's own rate stands. Otherwise the driver may round the interval: read it back.
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  parm.parm.capture.timeperframe.numerator = config.interval.numerator;
  parm.parm.capture.timeperframe.denominator = config.interval.denominator;
  interval_kept_ = false;
  interval_ = config.interval;
  if (sys_.ioctl(fd_, VIDIOC_S_PARM, &parm) == -1) {
    const int err = errno;
    if (err != ENOTTY && err != EINVAL) return fail("VIDIOC_S_PARM", err);
    interval_kept_ = true;
  }
  v4l2_streamparm got{};
  got.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (sys_.ioctl(fd_, VIDIOC_G_PARM, &got) == 0 && got.parm.capture.timeperframe.denominator != 0)
    interval_ = {got.parm.capture.timeperframe.numerator,
                 got.parm.capture.timeperframe.denominator};
  else if (!interval_kept_)
    interval_ = {parm.parm.capture.timeperframe.numerator,
                 parm.parm.capture.timeperframe.denominator};
  return {};
}

Status V4l2VideoSource::map_buffers(const VideoConfig& config) {
  v4l2_requestbuffers req{};
  req.count = config.buffer_count;
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  SWARMLOC_TRY(xioctl(VIDIOC_REQBUFS, &req, "VIDIOC_REQBUFS"));
  buffers_.assign(req.count, Buffer{});
  const auto undo = [this](Error e) {
    release_buffers();
    return e;
  };
  if (req.count < 3)
    return undo(make_error(
        ErrorKind::unsupported,
        info_.path + ": driver granted only " + std::to_string(req.count) + " buffers (need 3)"));
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (auto s = xioctl(VIDIOC_QUERYBUF, &b, "VIDIOC_QUERYBUF"); !s)
      return undo(std::move(s).error());
    void* addr = sys_.mmap(b.length, fd_, static_cast<off_t>(b.m.offset));
    if (addr == MAP_FAILED) return undo(fail("mmap", errno));
    buffers_[i] = {addr, b.length};
  }
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (auto s = xioctl(VIDIOC_QBUF, &b, "VIDIOC_QBUF"); !s) return undo(std::move(s).error());
  }
  return {};
}

Status V4l2VideoSource::start(const VideoConfig& config) {
  if (streaming_) return make_error(ErrorKind::busy, info_.path + ": already streaming");
  if (config.buffer_count < 3 || config.buffer_count > 32)
    return make_error(
        ErrorKind::invalid_argument,
        info_.path + ": buffer_count must be in [3, 32] (one filling, one held, one queued)");
  SWARMLOC_TRY(set_format(config));
  SWARMLOC_TRY(set_interval(config));
  SWARMLOC_TRY(map_buffers(config));
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (auto s = xioctl(VIDIOC_STREAMON, &type, "VIDIOC_STREAMON"); !s) {
    release_buffers();
    return std::move(s).error();
  }
  streaming_ = true;
  config_ = config;
  held_ = -1;
  have_sequence_ = false;
  return {};
}

void V4l2VideoSource::release_buffers() {
  if (fd_ < 0) return;
  if (streaming_) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    sys_.ioctl(fd_, VIDIOC_STREAMOFF, &type);  // also dequeues every buffer
    streaming_ = false;
  }
  for (auto& b : buffers_)
    if (b.addr != nullptr) sys_.munmap(b.addr, b.length);
  if (!buffers_.empty()) {
    v4l2_requestbuffers req{};
    req.count = 0;  // frees the driver's buffers
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    sys_.ioctl(fd_, VIDIOC_REQBUFS, &req);
  }
  buffers_.clear();
  held_ = -1;
}

void V4l2VideoSource::stop() {
  release_buffers();
}

// STREAMOFF clears vb2's error flag (__vb2_queue_cancel) and returns every buffer to us, so all
// of them are queued again before STREAMON. On an unregistered node (unplugged) these ioctls
// fail with ENODEV: `disconnected`, and the caller reopens.
Status V4l2VideoSource::restart_stream() {
  held_ = -1;
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (sys_.ioctl(fd_, VIDIOC_STREAMOFF, &type) == -1)
    return fail("VIDIOC_STREAMOFF (restart after EIO)", errno);
  for (std::uint32_t i = 0; i < buffers_.size(); ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (sys_.ioctl(fd_, VIDIOC_QBUF, &b) == -1)
      return fail("VIDIOC_QBUF (restart after EIO)", errno);
  }
  if (sys_.ioctl(fd_, VIDIOC_STREAMON, &type) == -1)
    return fail("VIDIOC_STREAMON (restart after EIO)", errno);
  have_sequence_ = false;  // drivers count sequence numbers from 0 again after STREAMON
  ++stats_.stream_restarts;
  return {};
}

// The caller is done with the previous frame: give it back to the driver. `restarted` says
// whether that took a restart of the stream.
Status V4l2VideoSource::requeue_held(bool& restarted) {
  if (held_ >= 0) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = static_cast<std::uint32_t>(held_);
    held_ = -1;
    if (sys_.ioctl(fd_, VIDIOC_QBUF, &b) == -1) {
      const int err = errno;
      if (err != EIO) return fail("VIDIOC_QBUF", err);
      // vb2 refuses QBUF with EIO too while q->error is set (vb2_core_qbuf).
      restarted = true;
      SWARMLOC_TRY(restart_stream());
    }
  }
  return {};
}

// Drain: keep the newest buffer (`newest`, `got`), give the older ones straight back (never a
// stale frame); `lost` counts the sequence gaps. `queue_error`: the queue is in error and
// needs a restart (only when this call has not restarted it already, `restarted`).
Status V4l2VideoSource::drain(bool restarted, v4l2_buffer& newest, bool& got, bool& queue_error,
                              std::uint32_t& lost) {
  std::uint32_t skipped = 0, corrupt = 0;
  for (;;) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (sys_.ioctl(fd_, VIDIOC_DQBUF, &b) == -1) {
      if (errno == EAGAIN) break;
      const int err = errno;
      // vb2 with q->error set: EIO from every DQBUF (and QBUF) until STREAMOFF. The buffer we
      // hold comes back with the STREAMOFF of the restart, so it is not queued here.
      if (err == EIO && !restarted) {
        queue_error = true;
        break;
      }
      if (got) {  // put back what we hold before reporting
        sys_.ioctl(fd_, VIDIOC_QBUF, &newest);
      }
      return fail("VIDIOC_DQBUF", err);
    }
    if (have_sequence_ && b.sequence > last_sequence_ + 1) lost += b.sequence - last_sequence_ - 1;
    last_sequence_ = b.sequence;
    have_sequence_ = true;
    // Delivered but unusable (the driver flagged it, or fewer bytes than a whole frame: the
    // rest of the buffer holds an older frame's rows). Counted apart from sequence gaps.
    if ((b.flags & V4L2_BUF_FLAG_ERROR) || b.bytesused < min_bytes_ || b.bytesused == 0) {
      ++corrupt;
      if (auto q = xioctl(VIDIOC_QBUF, &b, "VIDIOC_QBUF"); !q) {
        if (got) sys_.ioctl(fd_, VIDIOC_QBUF, &newest);
        stats_.corrupt += corrupt;
        return std::move(q).error();
      }
      continue;
    }
    if (got) {
      ++skipped;
      SWARMLOC_TRY(xioctl(VIDIOC_QBUF, &newest, "VIDIOC_QBUF"));
    }
    newest = b;
    got = true;
  }
  stats_.dropped += lost;
  stats_.corrupt += corrupt;
  stats_.skipped_stale += skipped;
  return {};
}

Result<FrameView> V4l2VideoSource::next_frame(TimePoint deadline) {
  if (!streaming_) return make_error(ErrorKind::invalid_argument, info_.path + ": not streaming");
  bool restarted = false;
  SWARMLOC_TRY(requeue_held(restarted));
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - SystemClock::instance().now());
    pollfd p{fd_, POLLIN, 0};
    const int r = sys_.poll(&p, 1, static_cast<int>(std::max<std::int64_t>(0, left.count())));
    if (r == -1) {
      if (errno == EINTR) continue;
      return fail("poll", errno);
    }
    if (r == 0)
      return make_error(ErrorKind::timeout, info_.path + ": no frame before the deadline");
    // POLLERR (uvcvideo on unplug) falls through: DQBUF finds the queue cancelled, and the
    // next ioctl on the unregistered node (our VIDIOC_QBUF) fails with ENODEV -> disconnected.
    v4l2_buffer newest{};
    bool got = false, queue_error = false;
    std::uint32_t lost = 0;
    SWARMLOC_TRY(drain(restarted, newest, got, queue_error, lost));
    if (queue_error) {  // once per call: a queue that fails again right away is reported
      restarted = true;
      SWARMLOC_TRY(restart_stream());
      continue;
    }
    if (!got) {
      if (SystemClock::instance().now() >= deadline)
        return make_error(ErrorKind::timeout, info_.path + ": no frame before the deadline");
      continue;
    }
    if ((newest.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) != V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) {
      sys_.ioctl(fd_, VIDIOC_QBUF, &newest);
      return make_error(
          ErrorKind::protocol,
          info_.path +
              ": buffer timestamps are not CLOCK_MONOTONIC; cannot pair with sensor times");
    }
    soe_ = (newest.flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) == V4L2_BUF_FLAG_TSTAMP_SRC_SOE;
    held_ = static_cast<int>(newest.index);
    ++stats_.frames;
    FrameView v;
    const Buffer& buf = buffers_.at(newest.index);
    v.data = std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(buf.addr),
                                           std::min<std::size_t>(newest.bytesused, buf.length));
    v.format = config_.format;
    v.width = config_.width;
    v.height = config_.height;
    v.stride = stride_;
    v.timestamp = TimePoint{std::chrono::seconds(newest.timestamp.tv_sec) +
                            std::chrono::microseconds(newest.timestamp.tv_usec)};
    v.timestamp_source = soe_ ? TimestampSource::start_of_exposure : TimestampSource::end_of_frame;
    v.sequence = newest.sequence;
    v.dropped_before = lost;
    return v;
  }
}

Status V4l2VideoSource::set_control(VideoControl control, std::int32_t value) {
  v4l2_control c{};
  c.id = control_id(control);
  c.value = value;
  if (control ==
      VideoControl::auto_exposure)  // ours: 0 manual / 1 auto; UVC: 1 manual / 3 aperture priority
    c.value = value ? V4L2_EXPOSURE_APERTURE_PRIORITY : V4L2_EXPOSURE_MANUAL;
  if (sys_.ioctl(fd_, VIDIOC_S_CTRL, &c) == -1) {
    const int err = errno;
    if (err != EINVAL) return fail("VIDIOC_S_CTRL", err);
    // EINVAL means either "no such control" or "value not supported" (a menu item the driver
    // does not offer, e.g. EXPOSURE_AUTO's aperture priority on some UVC cameras): ask.
    v4l2_queryctrl q{};
    q.id = c.id;
    if (sys_.ioctl(fd_, VIDIOC_QUERYCTRL, &q) == -1 || (q.flags & V4L2_CTRL_FLAG_DISABLED))
      return make_error(ErrorKind::unsupported,
                        info_.path + ": control not supported by this camera");
    return Error{ErrorKind::invalid_argument, err,
                 info_.path + ": " + cstr(q.name, sizeof q.name) + " does not accept the value " +
                     std::to_string(c.value)};
  }
  return {};
}

Result<std::int32_t> V4l2VideoSource::get_control(VideoControl control) {
  v4l2_control c{};
  c.id = control_id(control);
  if (sys_.ioctl(fd_, VIDIOC_G_CTRL, &c) == -1) {
    const int err = errno;
    if (err == EINVAL)
      return make_error(ErrorKind::unsupported,
                        info_.path + ": control not supported by this camera");
    return fail("VIDIOC_G_CTRL", err);
  }
  if (control == VideoControl::auto_exposure) return c.value == V4L2_EXPOSURE_MANUAL ? 0 : 1;
  return c.value;
}

Result<std::vector<V4l2DeviceInfo>> list_v4l2_devices(V4l2Sys& sys) {
  std::vector<V4l2DeviceInfo> out;
  std::error_code ec;
  std::vector<std::string> paths;
  for (const auto& e : std::filesystem::directory_iterator("/dev", ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("video", 0) == 0) paths.push_back(e.path().string());
  }
  if (ec) return Error{ErrorKind::io, ec.value(), "cannot list /dev"};
  std::sort(paths.begin(), paths.end());
  for (const auto& p : paths) {
    const int fd = sys.open(p.c_str(), O_RDWR | O_NONBLOCK);
    if (fd < 0) continue;  // busy or no permission: skip, the caller can open it to see why
    auto info = query(sys, fd, p);
    sys.close(fd);
    if (info) out.push_back(std::move(*info));  // metadata nodes (uvcvideo's second node) drop out
  }
  return out;
}

}  // namespace swarmloc::hal::sys
