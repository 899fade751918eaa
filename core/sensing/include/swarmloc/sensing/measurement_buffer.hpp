// Time-stamped measurement buffer (thesis §3.3.1): LiDAR ranges and servo encoder positions are
// stored with their timestamps so that the measurement belonging to an image is read at the
// image's (mid-exposure) time, not whatever arrived last.
//
// at(t) interpolates linearly between the two samples around t (on the circle for angles) and
// returns an explicit "no data" reason when it cannot: the thesis returned "a negative large
// number"; here there is no sentinel to mistake for a reading.
#pragma once

#include <cstddef>
#include <deque>
#include <string_view>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::sensing {

using hal::Duration;
using hal::TimePoint;

enum class NoData : std::uint8_t {
  empty,    // nothing stored yet
  too_old,  // t is before the oldest stored sample (evicted by age, or before the first)
  future,   // t is after the newest sample: it has not been measured yet
  gap,      // the samples around t are further apart than max_gap (a dropout)
  invalid,  // the nearest sample was flagged invalid (e.g. taken while the head slewed)
};
std::string_view to_string(NoData reason) noexcept;

struct BufferConfig {
  Duration max_age = std::chrono::seconds(2);           // samples older than newest - max_age go
  Duration max_gap = std::chrono::milliseconds(120);    // > 2 LiDAR periods at 20 Hz
  Duration tolerance = std::chrono::microseconds(500);  // t this close past the newest is "now"
  double period = 0.0;  // 0: plain linear; > 0: values live on a circle of this period
};

// The value at t, or why there is none.
class Lookup {
 public:
  static Lookup of(double v) { return Lookup(v); }
  static Lookup none(NoData why) { return Lookup(why); }
  [[nodiscard]] bool ok() const noexcept { return ok_; }
  explicit operator bool() const noexcept { return ok_; }
  [[nodiscard]] double value() const noexcept { return value_; }    // only when ok()
  [[nodiscard]] NoData reason() const noexcept { return reason_; }  // only when !ok()

 private:
  explicit Lookup(double v) : ok_(true), value_(v) {}
  explicit Lookup(NoData r) : reason_(r) {}
  bool ok_ = false;
  double value_ = 0.0;
  NoData reason_ = NoData::empty;
};

class MeasurementBuffer {
 public:
  struct Sample {
    TimePoint t;
    double value;
    bool valid;
  };

  explicit MeasurementBuffer(BufferConfig config = {});
  static hal::Result<MeasurementBuffer> create(BufferConfig config);

  // Appends a sample. Timestamps must increase strictly (a driver that repeats or reorders
  // times is a bug worth hearing about); samples older than newest - max_age are dropped.
  hal::Status push(TimePoint t, double value, bool valid = true);

  // Interpolated value at t: linear between neighbours; on the circle (shortest way) when
  // period > 0, result wrapped into [0, period). A sample exactly at t is returned as is.
  // An invalid neighbour makes the lookup invalid.
  [[nodiscard]] Lookup at(TimePoint t) const;

  // Mean rate of change (value per second) over [t - window, t], unwrapped for angles.
  [[nodiscard]] Lookup rate_at(TimePoint t, Duration window) const;

  [[nodiscard]] std::size_t size() const noexcept { return samples_.size(); }
  [[nodiscard]] bool empty() const noexcept { return samples_.empty(); }
  [[nodiscard]] const Sample& newest() const { return samples_.back(); }
  [[nodiscard]] const Sample& oldest() const { return samples_.front(); }
  void clear() { samples_.clear(); }
  [[nodiscard]] const BufferConfig& config() const noexcept { return config_; }

 private:
  [[nodiscard]] double interpolate(const Sample& a, const Sample& b, TimePoint t) const;
  BufferConfig config_;
  std::deque<Sample> samples_;
};

}  // namespace swarmloc::sensing
