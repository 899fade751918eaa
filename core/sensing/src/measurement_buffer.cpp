#include "swarmloc/sensing/measurement_buffer.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace swarmloc::sensing {

std::string_view to_string(NoData reason) noexcept {
  switch (reason) {
    case NoData::empty:
      return "empty";
    case NoData::too_old:
      return "too old";
    case NoData::future:
      return "future";
    case NoData::gap:
      return "gap";
    case NoData::invalid:
      return "invalid";
  }
  return "?";
}

MeasurementBuffer::MeasurementBuffer(BufferConfig config) : config_(config) {}

hal::Result<MeasurementBuffer> MeasurementBuffer::create(BufferConfig config) {
  if (config.max_age <= Duration::zero())
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           "measurement buffer: max_age must be > 0");
  if (config.max_gap <= Duration::zero())
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           "measurement buffer: max_gap must be > 0");
  if (config.tolerance < Duration::zero())
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           "measurement buffer: tolerance must be >= 0");
  if (!(config.period >= 0.0) || !std::isfinite(config.period))
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           "measurement buffer: period must be finite and >= 0");
  return MeasurementBuffer(config);
}

hal::Status MeasurementBuffer::push(TimePoint t, double value, bool valid) {
  if (!std::isfinite(value))
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           "measurement buffer: non-finite value refused");
  if (!samples_.empty() && t <= samples_.back().t)
    return hal::make_error(
        hal::ErrorKind::invalid_argument,
        "measurement buffer: timestamp " + std::to_string(t.time_since_epoch().count()) +
            " ns is not after the newest " +
            std::to_string(samples_.back().t.time_since_epoch().count()) + " ns");
  if (config_.period > 0) {
    value = std::fmod(value, config_.period);
    if (value < 0) value += config_.period;
  }
  samples_.push_back({t, value, valid});
  const TimePoint horizon = t - config_.max_age;
  while (samples_.size() > 1 && samples_.front().t < horizon) samples_.pop_front();
  return {};
}

double MeasurementBuffer::interpolate(const Sample& a, const Sample& b, TimePoint t) const {
  const double f = std::chrono::duration<double>(t - a.t).count() /
                   std::chrono::duration<double>(b.t - a.t).count();
  if (config_.period <= 0) return a.value + f * (b.value - a.value);
  // shortest way round the circle: 4090 -> 6 steps is +12, not -4084
  const double p = config_.period;
  double d = std::fmod(b.value - a.value, p);
  if (d >= p / 2) d -= p;
  if (d < -p / 2) d += p;
  double v = std::fmod(a.value + f * d, p);
  if (v < 0) v += p;
  return v;
}

Lookup MeasurementBuffer::at(TimePoint t) const {
  if (samples_.empty()) return Lookup::none(NoData::empty);
  const Sample& last = samples_.back();
  if (t > last.t + config_.tolerance) return Lookup::none(NoData::future);
  if (t >= last.t) return last.valid ? Lookup::of(last.value) : Lookup::none(NoData::invalid);
  if (t < samples_.front().t) return Lookup::none(NoData::too_old);
  // first sample with time > t; its predecessor has time <= t
  const auto hi = std::upper_bound(samples_.begin(), samples_.end(), t,
                                   [](TimePoint x, const Sample& s) { return x < s.t; });
  const Sample& b = *hi;
  const Sample& a = *(hi - 1);
  if (a.t == t) return a.valid ? Lookup::of(a.value) : Lookup::none(NoData::invalid);
  if (b.t - a.t > config_.max_gap) return Lookup::none(NoData::gap);
  if (!a.valid || !b.valid) return Lookup::none(NoData::invalid);
  return Lookup::of(interpolate(a, b, t));
}

Lookup MeasurementBuffer::rate_at(TimePoint t, Duration window) const {
  const Lookup now = at(t);
  if (!now) return now;
  const Lookup before = at(t - window);
  if (!before) return before;
  double d = now.value() - before.value();
  if (config_.period > 0) {
    const double p = config_.period;
    d = std::fmod(d, p);
    if (d >= p / 2) d -= p;
    if (d < -p / 2) d += p;
  }
  return Lookup::of(d / std::chrono::duration<double>(window).count());
}

}  // namespace swarmloc::sensing
