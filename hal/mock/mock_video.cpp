#include "swarmloc/hal/mock/mock_video.hpp"

#include <algorithm>

namespace swarmloc::hal::mock {

namespace {
Error unplugged(const std::string& name) {
  return make_error(ErrorKind::disconnected, name + ": device unplugged (ENODEV)");
}
}  // namespace

MockVideoSource::MockVideoSource(Clock& clock, std::vector<VideoMode> modes,
                                 FrameGenerator generator, std::string name, FrameTiming timing)
    : clock_(clock),
      modes_(std::move(modes)),
      generator_(std::move(generator)),
      name_(std::move(name)),
      timing_(std::move(timing)) {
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
    if (m.format != config.format || m.width != config.width || m.height != config.height)
      return false;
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
  interval_ = std::chrono::duration_cast<Duration>(std::chrono::duration<double>(
      double(config.interval.numerator) / config.interval.denominator));
  start_time_ = clock_.now();
  last_index_ = -1;
  streaming_ = true;
  ++starts_;
  return {};
}

TimePoint MockVideoSource::capture_locked(std::int64_t index) const {
  return start_time_ + (index + timing_.first_capture) * interval_;
}

TimePoint MockVideoSource::arrival_locked(std::int64_t index) const {
  const TimePoint t = capture_locked(index);
  return timing_.arrival_delay ? t + std::max(Duration{}, timing_.arrival_delay(index)) : t;
}

// The newest frame in by `now` (last_index_ if none since): down from the newest captured one,
// the first whose arrival is past.
std::int64_t MockVideoSource::newest_arrived_locked(TimePoint now) const {
  std::int64_t k = (now - start_time_) / interval_ - timing_.first_capture;
  while (k > last_index_ && arrival_locked(k) > now) --k;
  return std::max(k, last_index_);
}

// A blocking wait that found no frame returns at its deadline, like a poll() that saw nothing.
Result<FrameView> MockVideoSource::wait_out(std::unique_lock<std::mutex>& lock, TimePoint now,
                                            TimePoint deadline) {
  if (now < deadline) {
    lock.unlock();
    clock_.sleep_until(deadline);
  }
  return make_error(ErrorKind::timeout, name_ + ": no frame before the deadline");
}

Result<FrameView> MockVideoSource::next_frame(TimePoint deadline) {
  std::unique_lock lock(mutex_);
  if (disconnected_) return unplugged(name_);
  if (!streaming_) return make_error(ErrorKind::invalid_argument, name_ + ": not streaming");
  if (queue_error_) restart_stream_locked();
  std::uint32_t lost = 0;  // since the previous frame handed out
  for (;;) {
    const TimePoint now = clock_.now();
    if (stalled_) return wait_out(lock, now, deadline);
    const std::int64_t newest = newest_arrived_locked(now);
    if (newest == last_index_) {  // nothing new yet: wait for the next frame to arrive
      const TimePoint next = arrival_locked(last_index_ + 1);
      if (next > deadline) return wait_out(lock, now, deadline);
      lock.unlock();
      clock_.sleep_until(next);
      lock.lock();
      if (disconnected_) return unplugged(name_);
      continue;
    }
    // queued frames older than the newest are drained unprocessed
    stats_.skipped_stale += static_cast<std::uint64_t>(newest - last_index_ - 1);
    last_index_ = newest;
    if (drop_pending_ == 0) return deliver_locked(newest, lost);
    --drop_pending_;
    ++lost;
    ++stats_.dropped;
  }
}

Result<FrameView> MockVideoSource::deliver_locked(std::int64_t index, std::uint32_t lost) {
  const auto seq = static_cast<std::uint32_t>(index);  // V4L2 sequences start at 0
  SWARMLOC_TRY(generator_(seq, capture_locked(index), config_, frame_));
  FrameView v;
  v.data = frame_.data;
  v.format = config_.format;
  v.width = config_.width;
  v.height = config_.height;
  v.stride = frame_.stride;
  v.timestamp = arrival_locked(index);
  v.timestamp_source = timing_.timestamp_source;
  v.sequence = seq;
  v.dropped_before = lost;
  ++stats_.frames;
  return v;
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
  last_index_ = -1;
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
bool MockVideoSource::disconnected() const {
  std::lock_guard lock(mutex_);
  return disconnected_;
}
bool MockVideoSource::stalled() const {
  std::lock_guard lock(mutex_);
  return stalled_;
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
