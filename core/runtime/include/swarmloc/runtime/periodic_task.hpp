// One of the unit's fixed-rate tasks (encoder 100 Hz, LiDAR 20 Hz, detector frames): when it
// is due and when next. A run that comes late skips what it missed instead of bursting to
// catch up: a burst of encoder reads would only delay the frame task behind it.
#pragma once

#include "swarmloc/hal/clock.hpp"

namespace swarmloc::runtime {

// 1/hz as a clock duration.
hal::Duration period_of(double hz);

class PeriodicTask {
 public:
  PeriodicTask() = default;
  explicit PeriodicTask(hal::Duration period) : period_(period) {}

  // The first run is due at `t`.
  void start_at(hal::TimePoint t) { next_ = t; }
  // Whether the task is due at `now`; if so, the run is taken: the next one is due a period
  // after this one, or a period after `now` if the task fell that far behind.
  bool take(hal::TimePoint now);

  [[nodiscard]] hal::TimePoint next() const { return next_; }
  [[nodiscard]] hal::Duration period() const { return period_; }

 private:
  hal::Duration period_{};
  hal::TimePoint next_{};
};

}  // namespace swarmloc::runtime
