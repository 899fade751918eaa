// The V4L2 backend against a fake driver beneath its system calls: buffer lifecycle (mmap,
// QBUF/DQBUF, STREAMOFF + munmap on every path), drain-to-newest, sequence gaps, ENODEV,
// a queue in error (EIO) restarted in place.
#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/mman.h>
#include <catch2/catch.hpp>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <deque>
#include <map>

#include "swarmloc/hal/linux/v4l2_video.hpp"

using namespace swarmloc::hal;
using namespace std::chrono_literals;

namespace {

struct FakeDriver final : sys::V4l2Sys {
  static constexpr int kFd = 42;
  std::uint32_t width = 64, height = 32, granted = 4;
  std::vector<std::vector<std::uint8_t>> bufs;
  std::deque<std::uint32_t> queued, done;
  std::map<std::uint32_t, std::uint32_t> seq_of;
  std::uint32_t sequence = 0;
  bool streaming = false, unplugged = false, fail_streamon = false;
  // vb2's q->error: POLLERR, EIO from DQBUF and QBUF until STREAMOFF clears it.
  bool queue_error = false;
  bool error_again_on_streamon = false;  // a queue that fails again as soon as it restarts
  bool unplug_with_eio = false;  // the driver set q->error before the node went away (gspca)
  int streamons = 0;
  int s_parm_errno = 0;                             // ENOTTY: a driver without S_PARM
  v4l2_fract accepted_interval{1, 30};              // what G_PARM reports
  std::map<std::uint32_t, std::uint32_t> short_by;  // buffer index -> bytes missing at DQBUF
  std::map<std::uint32_t, bool> error_flag;         // buffer index -> V4L2_BUF_FLAG_ERROR at DQBUF
  std::map<std::uint32_t, std::vector<int>> menus{
      {V4L2_CID_EXPOSURE_AUTO, {V4L2_EXPOSURE_MANUAL, V4L2_EXPOSURE_APERTURE_PRIORITY}}};
  int mapped = 0, streamoffs = 0, closed = 0;
  std::uint32_t ts_flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE;
  std::map<std::uint32_t, int> ctrls{{V4L2_CID_EXPOSURE_ABSOLUTE, 156},
                                     {V4L2_CID_EXPOSURE_AUTO, 3}};

  // The camera captures n frames into queued buffers; with none queued the frame is lost.
  void capture(int n) {
    for (int i = 0; i < n; ++i, ++sequence) {
      if (queued.empty()) continue;
      const auto idx = queued.front();
      queued.pop_front();
      std::fill(bufs[idx].begin(), bufs[idx].end(), static_cast<std::uint8_t>(sequence));
      seq_of[idx] = sequence;
      done.push_back(idx);
    }
  }

  int open(const char*, int flags) override {
    REQUIRE((flags & O_NONBLOCK));
    return kFd;
  }
  int close(int) override { return ++closed, 0; }
  void* mmap(std::size_t length, int, off_t offset) override {
    REQUIRE(length == bufs.at(static_cast<std::size_t>(offset) / 4096).size());
    ++mapped;
    return bufs[static_cast<std::size_t>(offset) / 4096].data();
  }
  int munmap(void*, std::size_t) override { return --mapped, 0; }
  int poll(pollfd* fds, unsigned, int) override {
    if (unplugged || queue_error) return fds[0].revents = POLLERR, 1;
    if (done.empty()) return 0;
    fds[0].revents = POLLIN;
    return 1;
  }
  int ioctl(int, unsigned long req, void* arg) override {
    if (unplugged && unplug_with_eio && req == VIDIOC_DQBUF) return errno = EIO, -1;
    if (unplugged && req != VIDIOC_STREAMOFF && req != VIDIOC_REQBUFS) return errno = ENODEV, -1;
    if (queue_error && (req == VIDIOC_QBUF || req == VIDIOC_DQBUF)) return errno = EIO, -1;
    switch (req) {
      case VIDIOC_QUERYCAP: {
        auto* c = static_cast<v4l2_capability*>(arg);
        std::strcpy(reinterpret_cast<char*>(c->card), "See3CAM_130");
        std::strcpy(reinterpret_cast<char*>(c->driver), "uvcvideo");
        c->capabilities = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
        return 0;
      }
      case VIDIOC_ENUM_FMT: {
        auto* f = static_cast<v4l2_fmtdesc*>(arg);
        const std::uint32_t fmts[] = {V4L2_PIX_FMT_UYVY, V4L2_PIX_FMT_NV12, V4L2_PIX_FMT_MJPEG};
        if (f->index >= 3) return errno = EINVAL, -1;
        f->pixelformat = fmts[f->index];
        return 0;
      }
      case VIDIOC_ENUM_FRAMESIZES: {
        auto* f = static_cast<v4l2_frmsizeenum*>(arg);
        if (f->index >= 2) return errno = EINVAL, -1;
        f->type = V4L2_FRMSIZE_TYPE_DISCRETE;
        f->discrete =
            f->index == 0 ? v4l2_frmsize_discrete{1920, 1080} : v4l2_frmsize_discrete{64, 32};
        return 0;
      }
      case VIDIOC_ENUM_FRAMEINTERVALS: {
        auto* f = static_cast<v4l2_frmivalenum*>(arg);
        if (f->index >= 2) return errno = EINVAL, -1;
        f->type = V4L2_FRMIVAL_TYPE_DISCRETE;
        f->discrete = {1, f->index == 0 ? 30u : 15u};
        return 0;
      }
      case VIDIOC_S_FMT: {
        auto* f = static_cast<v4l2_format*>(arg);
        if (f->fmt.pix.width > 1920) f->fmt.pix.width = 1920;  // drivers adjust, never fail
        f->fmt.pix.bytesperline = f->fmt.pix.width * 2;
        f->fmt.pix.sizeimage = f->fmt.pix.bytesperline * f->fmt.pix.height;
        width = f->fmt.pix.width;
        height = f->fmt.pix.height;
        return 0;
      }
      case VIDIOC_S_PARM: {
        if (s_parm_errno != 0) return errno = s_parm_errno, -1;
        auto* p = static_cast<v4l2_streamparm*>(arg);
        p->parm.capture.timeperframe = accepted_interval;  // the driver rounds to what it can do
        return 0;
      }
      case VIDIOC_G_PARM: {
        auto* p = static_cast<v4l2_streamparm*>(arg);
        p->parm.capture.timeperframe = accepted_interval;
        return 0;
      }
      case VIDIOC_QUERYCTRL: {
        auto* q = static_cast<v4l2_queryctrl*>(arg);
        if (!ctrls.count(q->id)) return errno = EINVAL, -1;
        std::strcpy(reinterpret_cast<char*>(q->name), "Auto Exposure");
        return 0;
      }
      case VIDIOC_REQBUFS: {
        auto* r = static_cast<v4l2_requestbuffers*>(arg);
        REQUIRE(r->memory == V4L2_MEMORY_MMAP);
        if (r->count == 0) {
          bufs.clear();
          return 0;
        }
        r->count = std::min(r->count, granted);
        bufs.assign(r->count, std::vector<std::uint8_t>(width * height * 2));
        return 0;
      }
      case VIDIOC_QUERYBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        b->length = static_cast<std::uint32_t>(bufs.at(b->index).size());
        b->m.offset = b->index * 4096;
        return 0;
      }
      case VIDIOC_QBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        REQUIRE(b->index < bufs.size());
        REQUIRE(std::find(queued.begin(), queued.end(), b->index) == queued.end());
        queued.push_back(b->index);
        return 0;
      }
      case VIDIOC_DQBUF: {
        if (done.empty()) return errno = EAGAIN, -1;
        auto* b = static_cast<v4l2_buffer*>(arg);
        b->index = done.front();
        done.pop_front();
        b->sequence = seq_of[b->index];
        b->bytesused = static_cast<std::uint32_t>(bufs[b->index].size()) - short_by[b->index];
        b->flags = ts_flags | (error_flag[b->index] ? V4L2_BUF_FLAG_ERROR : 0u);
        b->timestamp = {100, static_cast<long>(b->sequence) * 33333};
        return 0;
      }
      case VIDIOC_STREAMON:
        if (fail_streamon) return errno = EIO, -1;
        streaming = true;
        ++streamons;
        queue_error = error_again_on_streamon;
        return 0;
      case VIDIOC_STREAMOFF:
        ++streamoffs;
        streaming = false;
        queue_error = false;
        queued.clear();
        done.clear();
        return 0;
      case VIDIOC_S_CTRL: {
        auto* c = static_cast<v4l2_control*>(arg);
        if (!ctrls.count(c->id)) return errno = EINVAL, -1;
        if (menus.count(c->id) &&
            std::find(menus[c->id].begin(), menus[c->id].end(), c->value) == menus[c->id].end())
          return errno = EINVAL, -1;  // a menu item this camera does not offer
        ctrls[c->id] = c->value;
        return 0;
      }
      case VIDIOC_G_CTRL: {
        auto* c = static_cast<v4l2_control*>(arg);
        if (!ctrls.count(c->id)) return errno = EINVAL, -1;
        c->value = ctrls[c->id];
        return 0;
      }
      default:
        return errno = ENOTTY, -1;
    }
  }
};

VideoConfig small() {
  return VideoConfig{PixelFormat::uyvy, 64, 32, {1, 30}, 4};
}

}  // namespace

TEST_CASE("v4l2: modes are enumerated from the driver, unknown fourccs skipped") {
  FakeDriver drv;
  auto cam = sys::V4l2VideoSource::open("/dev/video0", drv);
  REQUIRE(cam.ok());
  CHECK((*cam)->info().card == "See3CAM_130");
  auto modes = (*cam)->modes();
  REQUIRE(modes.ok());
  REQUIRE(modes->size() == 4);  // UYVY and MJPG, two sizes each; NV12 is not ours
  CHECK(modes->at(0).format == PixelFormat::uyvy);
  CHECK(modes->at(0).width == 1920);
  CHECK(modes->at(0).intervals.size() == 2);
  CHECK(modes->at(0).intervals[0].fps() == Approx(30));
  CHECK(modes->at(3).format == PixelFormat::mjpeg);
}

TEST_CASE("v4l2: streaming hands out the newest frame with monotonic timestamps") {
  FakeDriver drv;
  auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", drv).value());
  REQUIRE(cam->start(small()).ok());
  CHECK(drv.mapped == 4);
  CHECK(drv.queued.size() == 4);
  drv.capture(1);
  auto f = cam->next_frame(SystemClock::instance().now() + 100ms);
  REQUIRE(f.ok());
  CHECK(f->sequence == 0);
  CHECK(f->stride == 128);
  CHECK(f->data.size() == 64u * 32 * 2);
  CHECK(cam->timestamps_start_of_exposure());
  CHECK(f->timestamp_source == TimestampSource::start_of_exposure);
  CHECK(f->timestamp == TimePoint{100s});
  // three frames arrive while we process: only the newest is handed out, the others re-queued
  drv.capture(3);
  f = cam->next_frame(SystemClock::instance().now() + 100ms);
  REQUIRE(f.ok());
  CHECK(f->sequence == 3);
  CHECK(f->data[0] == 3);
  CHECK(f->dropped_before == 0);
  CHECK(cam->stats().skipped_stale == 2);
  CHECK(drv.queued.size() == 3);  // all but the one we hold
}

TEST_CASE("v4l2: sequence gaps are counted as dropped frames") {
  FakeDriver drv;
  auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", drv).value());
  REQUIRE(cam->start(small()).ok());
  drv.capture(1);
  REQUIRE(cam->next_frame(SystemClock::instance().now() + 100ms).ok());
  drv.queued.clear();  // the driver has no buffer: the next two frames are lost
  drv.capture(2);
  drv.queued = {1};
  drv.capture(1);
  auto f = cam->next_frame(SystemClock::instance().now() + 100ms);
  REQUIRE(f.ok());
  CHECK(f->sequence == 3);
  CHECK(f->dropped_before == 2);
  CHECK(cam->stats().dropped == 2);
}

TEST_CASE(
    "v4l2: flagged and short buffers are counted as corrupt, not dropped, and never handed out") {
  FakeDriver drv;
  auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", drv).value());
  REQUIRE(cam->start(small()).ok());
  drv.capture(1);
  REQUIRE(cam->next_frame(SystemClock::instance().now() + 100ms).ok());  // holds buffer 0
  drv.error_flag[1] = true;  // the next two buffers: one flagged, one with rows missing
  drv.short_by[2] = 64 * 2 * 5;
  drv.capture(2);
  auto none = cam->next_frame(SystemClock::instance().now() + 20ms);
  REQUIRE_FALSE(none.ok());
  CHECK(none.error().kind == ErrorKind::timeout);
  CHECK(cam->stats().corrupt == 2);
  CHECK(cam->stats().dropped == 0);  // no sequence was skipped: the frames came, unusable
  drv.capture(1);
  auto f = cam->next_frame(SystemClock::instance().now() + 100ms);
  REQUIRE(f.ok());
  CHECK(f->sequence == 3);
  CHECK(f->dropped_before == 0);
  CHECK(f->data.size() == 64u * 32u * 2u);
}

TEST_CASE("v4l2: the frame interval the driver accepted is read back") {
  FakeDriver drv;
  drv.accepted_interval = {1, 15};  // asked for 30 fps, the driver can do 15
  auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", drv).value());
  REQUIRE(cam->start(small()).ok());
  CHECK(cam->interval().denominator == 15);
  CHECK_FALSE(cam->interval_from_driver());
  CHECK_THAT(cam->describe(), Catch::Contains("15.00 fps"));
}

TEST_CASE("v4l2: a driver without S_PARM keeps its own rate and says so") {
  for (const int err : {ENOTTY, EINVAL}) {
    FakeDriver drv;
    drv.s_parm_errno = err;
    drv.accepted_interval = {1, 25};
    auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", drv).value());
    REQUIRE(cam->start(small()).ok());
    CHECK(cam->interval_from_driver());
    CHECK(cam->interval().denominator == 25);
    CHECK_THAT(cam->describe(), Catch::Contains("no VIDIOC_S_PARM"));
  }
  FakeDriver broken;
  broken.s_parm_errno = EIO;
  auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", broken).value());
  CHECK_FALSE(cam->start(small()).ok());
}

TEST_CASE(
    "v4l2: a menu value the camera does not offer is an invalid value, not a missing control") {
  FakeDriver drv;
  drv.menus[V4L2_CID_EXPOSURE_AUTO] = {V4L2_EXPOSURE_MANUAL};  // no aperture priority
  auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", drv).value());
  auto r = cam->set_control(VideoControl::auto_exposure, 1);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == ErrorKind::invalid_argument);
  CHECK_THAT(r.error().message, Catch::Contains("does not accept"));
  CHECK(cam->set_control(VideoControl::auto_exposure, 0).ok());
}

TEST_CASE("v4l2: no frame before the deadline is a timeout") {
  FakeDriver drv;
  auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", drv).value());
  REQUIRE(cam->start(small()).ok());
  CHECK(cam->next_frame(SystemClock::instance().now() + 5ms).error().kind == ErrorKind::timeout);
}

TEST_CASE("v4l2: unplug gives disconnected, and stop unmaps everything") {
  FakeDriver drv;
  auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", drv).value());
  REQUIRE(cam->start(small()).ok());
  drv.capture(1);
  REQUIRE(cam->next_frame(SystemClock::instance().now() + 100ms).ok());
  drv.unplugged = true;
  auto f = cam->next_frame(SystemClock::instance().now() + 100ms);
  REQUIRE_FALSE(f.ok());
  CHECK(f.error().kind == ErrorKind::disconnected);
  cam->stop();
  CHECK(drv.mapped == 0);
  CHECK(drv.streamoffs == 1);
  CHECK(drv.bufs.empty());  // REQBUFS(0)
}

TEST_CASE("v4l2: a queue in error (EIO) is restarted in place and frames flow again") {
  FakeDriver drv;
  auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", drv).value());
  REQUIRE(cam->start(small()).ok());
  drv.capture(1);
  REQUIRE(cam->next_frame(SystemClock::instance().now() + 100ms).ok());  // a buffer is held

  // Re-queueing the held buffer meets the error first (vb2 refuses QBUF with EIO too).
  drv.queue_error = true;
  auto f = cam->next_frame(SystemClock::instance().now() + 5ms);
  REQUIRE_FALSE(f.ok());
  CHECK(f.error().kind == ErrorKind::timeout);  // restarted: nothing captured since
  CHECK(drv.streamoffs == 1);
  CHECK(drv.streamons == 2);
  CHECK(drv.queued.size() == 4);  // every buffer queued again, the held one too
  drv.capture(1);
  auto g = cam->next_frame(SystemClock::instance().now() + 100ms);
  REQUIRE(g.ok());

  // No buffer held: DQBUF meets it (poll says POLLERR).
  drv.capture(1);
  drv.queue_error = true;
  REQUIRE(cam->next_frame(SystemClock::instance().now() + 100ms).error().kind ==
          ErrorKind::timeout);
  drv.capture(1);
  CHECK(cam->next_frame(SystemClock::instance().now() + 100ms).ok());
  CHECK(cam->stats().stream_restarts == 2);
  CHECK(drv.streamoffs == 2);
}

TEST_CASE(
    "v4l2: a queue that fails again right after its restart is an I/O error, restarted once per "
    "call") {
  FakeDriver drv;
  auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", drv).value());
  REQUIRE(cam->start(small()).ok());
  drv.error_again_on_streamon = true;
  drv.queue_error = true;
  auto f = cam->next_frame(SystemClock::instance().now() + 100ms);
  REQUIRE_FALSE(f.ok());
  CHECK(f.error().kind == ErrorKind::io);
  CHECK_THAT(f.error().message, Catch::Contains("VIDIOC_DQBUF"));
  CHECK(cam->stats().stream_restarts == 1);
  drv.error_again_on_streamon = false;
  CHECK(cam->next_frame(SystemClock::instance().now() + 5ms).error().kind == ErrorKind::timeout);
  CHECK(cam->stats().stream_restarts == 2);
}

TEST_CASE("v4l2: EIO from a node that went away is disconnected, not a restart") {
  FakeDriver drv;
  auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", drv).value());
  REQUIRE(cam->start(small()).ok());
  drv.unplugged = true;
  drv.unplug_with_eio = true;
  auto f = cam->next_frame(SystemClock::instance().now() + 100ms);
  REQUIRE_FALSE(f.ok());
  CHECK(f.error().kind == ErrorKind::disconnected);  // the restart's QBUF: ENODEV
  CHECK(cam->stats().stream_restarts == 0);
  cam->stop();
  CHECK(drv.mapped == 0);
}

TEST_CASE("v4l2: a failed STREAMON leaves nothing mapped, too few buffers is refused") {
  FakeDriver drv;
  auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", drv).value());
  drv.fail_streamon = true;
  CHECK_FALSE(cam->start(small()).ok());
  CHECK(drv.mapped == 0);
  CHECK(drv.bufs.empty());
  drv.fail_streamon = false;
  drv.granted = 2;
  auto s = cam->start(small());
  REQUIRE_FALSE(s.ok());
  CHECK_THAT(s.error().message, Catch::Contains("only 2 buffers"));
  CHECK(drv.mapped == 0);
  VideoConfig two = small();
  two.buffer_count = 2;
  CHECK(cam->start(two).error().kind == ErrorKind::invalid_argument);
}

TEST_CASE("v4l2: a size the driver adjusts is refused, naming both sizes") {
  FakeDriver drv;
  auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", drv).value());
  VideoConfig big = small();
  big.width = 4224;
  auto s = cam->start(big);
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().kind == ErrorKind::unsupported);
  CHECK_THAT(s.error().message, Catch::Contains("4224x32") && Catch::Contains("1920x32"));
}

TEST_CASE("v4l2: a driver stamping the end of the frame is told apart by its buffer flags") {
  FakeDriver drv;
  drv.ts_flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_EOF;
  auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", drv).value());
  REQUIRE(cam->start(small()).ok());
  drv.capture(1);
  auto f = cam->next_frame(SystemClock::instance().now() + 100ms);
  REQUIRE(f.ok());
  CHECK(f->timestamp_source == TimestampSource::end_of_frame);
  CHECK_FALSE(cam->timestamps_start_of_exposure());
}

TEST_CASE("v4l2: non-monotonic timestamps are refused") {
  FakeDriver drv;
  drv.ts_flags = V4L2_BUF_FLAG_TIMESTAMP_COPY;
  auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", drv).value());
  REQUIRE(cam->start(small()).ok());
  drv.capture(1);
  CHECK(cam->next_frame(SystemClock::instance().now() + 100ms).error().kind == ErrorKind::protocol);
}

TEST_CASE("v4l2: controls map to UVC control ids, unknown ones are unsupported") {
  FakeDriver drv;
  auto cam = std::move(sys::V4l2VideoSource::open("/dev/video0", drv).value());
  REQUIRE(cam->set_control(VideoControl::auto_exposure, 0).ok());
  CHECK(drv.ctrls[V4L2_CID_EXPOSURE_AUTO] == V4L2_EXPOSURE_MANUAL);
  CHECK(cam->get_control(VideoControl::auto_exposure).value() == 0);
  REQUIRE(cam->set_control(VideoControl::exposure_absolute, 100).ok());
  CHECK(cam->get_control(VideoControl::exposure_absolute).value() == 100);
  CHECK(cam->set_control(VideoControl::gain, 3).error().kind == ErrorKind::unsupported);
}

TEST_CASE("v4l2: opening a missing node is not_found") {
  auto r = sys::V4l2VideoSource::open("/dev/video-does-not-exist");
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == ErrorKind::not_found);
}
