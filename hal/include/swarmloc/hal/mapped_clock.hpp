// A clock that is a function of another: another machine's clock seen from this one (an
// offset, a drift), or the world a simulated device looks at from its own unit's clock. Only
// read, never slept on: whoever owns the source clock moves it.
#pragma once

#include <functional>
#include <utility>

#include "swarmloc/hal/clock.hpp"

namespace swarmloc::hal {

class MappedClock final : public Clock {
 public:
  MappedClock(const Clock& source, std::function<TimePoint(TimePoint)> map)
      : source_(source), map_(std::move(map)) {}
  [[nodiscard]] TimePoint now() const override { return map_(source_.now()); }
  void sleep_until(TimePoint) override {}

 private:
  const Clock& source_;
  std::function<TimePoint(TimePoint)> map_;
};

}  // namespace swarmloc::hal
