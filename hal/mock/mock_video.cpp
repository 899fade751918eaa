#include "swarmloc/hal/mock/mock_video.hpp"

#include <algorithm>

namespace swarmloc::hal::mock {

namespace {
Error unplugged(const std::string& name) {
  return make_error(ErrorKind::disconnected, name + ": device unplugged (ENODEV)");
}
}  // namespace

MockVideoSource::MockVideoSource(Clock& clock, std::vector<VideoMode> modes,
                                 FrameGenerator generator, std::string name)
    : clock_(clock), modes_(std::move(modes)), generator_(std::move(generator)), name_(std::move(name)) {
  for (auto c : {VideoControl::auto_exposure, VideoControl::exposure_absolute,
                 VideoControl::auto_white_balance, VideoControl::white_balance_temperature,
                 VideoControl::gain, VideoControl::brightness})
    controls_[c] = 0;
  controls_[VideoControl::auto_exposure] = 1;
  controls_[VideoControl::auto_white_balance] = 1;
  controls_[VideoControl::exposure_absolute] = 156;
  controls_[VideoControl::white_balance_temperature] = 4600;
}

Result<std::vector<VideoMode>> MockVideoSource::modes() {
  std::lock_guard lock(mutex_);
  if (disconnected_) return unplugged(name_);
  return modes_;
}

Status MockVideoSource::start(const VideoConfig& config) {
  std::lock_guard lock(mutex_);
  if (disconnected_) return unplugged(name_);
  if (streaming_) return make_error(ErrorKind::busy, name_ + ": already streaming");
  if (config.buffer_count < 3)
    return make_error(ErrorKind::invalid_argument, name_ + ": buffer_count must be >= 3");
  if (config.interval.numerator == 0 || config.interval.denominator == 0)
    return make_error(ErrorKind::invalid_argument, name_ + ": frame interval must be non-zero");
  const bool offered = std::any_of(modes_.begin(), modes_.end(), [&](const VideoMode& m) {
    if (m.format != config.format || m.width != config.width || m.height != config.height) return false;
    return std::any_of(m.intervals.begin(), m.intervals.end(), [&](const FrameInterval& i) {
      return std::uint64_t{i.numerator} * config.interval.denominator ==
             std::uint64_t{i.denominator} * config.interval.numerator;
    });
  });
  if (!offered)
    return make_error(ErrorKind::unsupported,
                      name_ + ": mode " + std::string(to_string(config.format)) + " " +
                          std::to_string(config.width) + "x" + std::to_string(config.height) +
                          " @ " + std::to_string(config.interval.fps()) + " fps is not offered");
  config_ = config;
  interval_ = std::chrono::duration_cast<Duration>(
      std::chrono::duration<double>(double(config.interval.numerator) / config.interval.denominator));
  start_time_ = clock_.now();
  delivered_ = 0;
  have_sequence_ = false;
  dropped_indices_.clear();
  streaming_ = true;
  ++starts_;
  return {};
}

Result<FrameView> MockVideoSource::next_frame(TimePoint deadline) {
  std::unique_lock lock(mutex_);
  if (disconnected_) return unplugged(name_);
  if (!streaming_) return make_error(ErrorKind::invalid_argument, name_ + ": not streaming");
  if (queue_error_) restart_stream_locked();
  for (;;) {
    const TimePoint now = clock_.now();
    if (stalled_) {
      if (now < deadline) {
        lock.unlock();
        clock_.sleep_until(deadline);
      }
      return make_error(ErrorKind::timeout, name_ + ": no frame before the deadline");
    }
    // frame k (k >= 1) is captured at start + k * interval
    const std::int64_t newest = (now - start_time_) / interval_;
    if (newest > delivered_) {
      // queued frames older than the newest are drained unprocessed; dropped ones never existed
      for (std::int64_t k = delivered_ + 1; k <= newest; ++k) {
        if (drop_pending_ > 0) {
          --drop_pending_;
          dropped_indices_.push_back(k);
        }
      }
      std::int64_t pick = newest;
      while (pick > delivered_ &&
             std::find(dropped_indices_.begin(), dropped_indices_.end(), pick) != dropped_indices_.end())
        --pick;
      if (pick <= delivered_) {
        delivered_ = newest;
        continue;  // everything new was lost: wait for the next one
      }
      std::uint32_t skipped = 0;
      for (std::int64_t k = delivered_ + 1; k < pick; ++k)
        if (std::find(dropped_indices_.begin(), dropped_indices_.end(), k) == dropped_indices_.end()) ++skipped;
      delivered_ = newest;
      const auto seq = static_cast<std::uint32_t>(pick - 1);  // V4L2 sequences start at 0
      const TimePoint t = start_time_ + pick * interval_;
      SWARMLOC_TRY(generator_(seq, t, config_, frame_));
      FrameView v;
      v.data = frame_.data;
      v.format = config_.format;
      v.width = config_.width;
      v.height = config_.height;
      v.stride = frame_.stride;
      v.timestamp = t;
      v.sequence = seq;
      // gaps in the sequence = frames lost; drained-but-existing frames are stale, not lost
      const std::uint32_t gap = have_sequence_ ? seq - last_sequence_ - 1 : seq;
      v.dropped_before = gap - skipped;
      stats_.dropped += v.dropped_before;
      stats_.skipped_stale += skipped;
      ++stats_.frames;
      last_sequence_ = seq;
      have_sequence_ = true;
      dropped_indices_.erase(std::remove_if(dropped_indices_.begin(), dropped_indices_.end(),
                                            [&](std::int64_t k) { return k <= pick; }),
                             dropped_indices_.end());
      return v;
    }
    const TimePoint next = start_time_ + (delivered_ + 1) * interval_;
    if (next > deadline) {
      if (now < deadline) {
        lock.unlock();
        clock_.sleep_until(deadline);
      }
      return make_error(ErrorKind::timeout, name_ + ": no frame before the deadline");
    }
    lock.unlock();
    clock_.sleep_until(next);
    lock.lock();
    if (disconnected_) return unplugged(name_);
  }
}

void MockVideoSource::stop() {
  std::lock_guard lock(mutex_);
  streaming_ = false;
  stalled_ = false;  // closing the device ends the stall: the next start() streams again
  queue_error_ = false;
}

void MockVideoSource::restart_stream_locked() {
  queue_error_ = false;
  start_time_ = clock_.now();
  delivered_ = 0;
  have_sequence_ = false;
  dropped_indices_.clear();
  ++stats_.stream_restarts;
}

Status MockVideoSource::set_control(VideoControl control, std::int32_t value) {
  std::lock_guard lock(mutex_);
  if (disconnected_) return unplugged(name_);
  auto it = controls_.find(control);
  if (it == controls_.end())
    return make_error(ErrorKind::unsupported, name_ + ": control not supported");
  it->second = value;
  return {};
}

Result<std::int32_t> MockVideoSource::get_control(VideoControl control) {
  std::lock_guard lock(mutex_);
  if (disconnected_) return unplugged(name_);
  auto it = controls_.find(control);
  if (it == controls_.end())
    return make_error(ErrorKind::unsupported, name_ + ": control not supported");
  return it->second;
}

VideoStats MockVideoSource::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

void MockVideoSource::drop_next(std::uint32_t frames) {
  std::lock_guard lock(mutex_);
  drop_pending_ += frames;
}
void MockVideoSource::disconnect() {
  std::lock_guard lock(mutex_);
  disconnected_ = true;
  streaming_ = false;
}
void MockVideoSource::queue_error() {
  std::lock_guard lock(mutex_);
  queue_error_ = true;
}
void MockVideoSource::stall() {
  std::lock_guard lock(mutex_);
  stalled_ = true;
}
void MockVideoSource::reconnect() {
  std::lock_guard lock(mutex_);
  disconnected_ = false;
}
bool MockVideoSource::streaming() const {
  std::lock_guard lock(mutex_);
  return streaming_;
}
int MockVideoSource::start_count() const {
  std::lock_guard lock(mutex_);
  return starts_;
}
void MockVideoSource::set_supported_controls(std::vector<VideoControl> controls) {
  std::lock_guard lock(mutex_);
  std::map<VideoControl, std::int32_t> kept;
  for (auto c : controls) kept[c] = controls_.count(c) ? controls_[c] : 0;
  controls_ = std::move(kept);
}

}  // namespace swarmloc::hal::mock
