#include "swarmloc/runtime/periodic_task.hpp"

#include <chrono>

namespace swarmloc::runtime {

hal::Duration period_of(double hz) {
  return std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double>(1.0 / hz));
}

bool PeriodicTask::take(hal::TimePoint now) {
  if (now < next_) return false;
  next_ += period_;
  if (next_ <= now) next_ = now + period_;
  return true;
}

}  // namespace swarmloc::runtime
