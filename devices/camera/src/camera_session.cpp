#include "swarmloc/camera/camera_session.hpp"

namespace swarmloc::camera {

CameraSession::CameraSession(VideoFactory factory, SessionConfig config, hal::Clock& clock)
    : factory_(std::move(factory)), config_(std::move(config)), clock_(clock) {}

CameraSession::~CameraSession() {
  close();
}

void CameraSession::close() {
  if (!source_) return;
  carried_ += source_->stats();
  source_->stop();
  source_.reset();
}

hal::VideoStats CameraSession::stats() const {
  hal::VideoStats s = carried_;
  if (source_) s += source_->stats();
  s.timeout_reopens = timeout_reopens_;  // the session's own count (a source reports none)
  return s;
}

hal::Status CameraSession::open() {
  SWARMLOC_TRY(start_source());
  if (ever_opened_) ++reconnects_;
  ever_opened_ = true;
  return {};
}

hal::Status CameraSession::start_source() {
  close();
  timeouts_in_a_row_ = 0;
  last_attempt_ = clock_.now();
  SWARMLOC_TRY_ASSIGN(auto src, factory_());
  // The modes are enumerated at every (re)open: a replug may change the USB link.
  SWARMLOC_TRY_ASSIGN(auto modes, src->modes());
  SWARMLOC_TRY_ASSIGN(auto cfg, choose_mode(modes, config_.mode));
  cfg.buffer_count = config_.buffer_count;
  exposure_100us_ = 0;
  if (config_.colour_lock) {
    SWARMLOC_TRY(lock_colour_controls(*src, *config_.colour_lock));
    exposure_100us_ = config_.colour_lock->exposure_100us;
  }
  SWARMLOC_TRY(src->start(cfg));
  source_ = std::move(src);
  modes_ = std::move(modes);
  video_ = cfg;
  return {};
}

hal::Result<hal::FrameView> CameraSession::next_frame(hal::TimePoint deadline) {
  if (!source_) {
    if (last_attempt_ && clock_.now() - *last_attempt_ < config_.reopen_interval)
      return hal::make_error(hal::ErrorKind::disconnected, "camera: unplugged, waiting to reopen");
    SWARMLOC_TRY(open());
  }
  auto f = source_->next_frame(deadline);
  if (f) timeouts_in_a_row_ = 0;
  if (!f) {
    if (f.error().kind == hal::ErrorKind::disconnected) {
      close();  // STREAMOFF/munmap happen in the source; reopen later
      last_attempt_ = clock_.now();
    } else if (f.error().kind == hal::ErrorKind::timeout && config_.reopen_after_timeouts > 0 &&
               ++timeouts_in_a_row_ >= config_.reopen_after_timeouts) {
      // Plugged in but silent, and the driver says nothing more: close and open the node again
      // (a new STREAMON submits the transfers again; the modes are enumerated again).
      hal::Error e = std::move(f).error();
      e.message +=
          " (" + std::to_string(config_.reopen_after_timeouts) + " in a row: camera reopened)";
      ++timeout_reopens_;
      if (auto s = start_source(); !s) e.message += "; the reopen failed: " + s.error().describe();
      return e;
    }
    return std::move(f).error();
  }
  if (config_.stamp_mid_exposure && exposure_100us_ > 0)
    f->timestamp =
        image_time(*f, std::chrono::microseconds(100LL * exposure_100us_), config_.latency);
  return f;
}

}  // namespace swarmloc::camera
