#include "swarmloc/hal/mock/mock_gpio.hpp"

#include <utility>

namespace swarmloc::hal::mock {

MockGpioLine::MockGpioLine(Clock& clock, std::string name, bool active_low, LinePull pull)
    : clock_(clock), name_(std::move(name)), active_low_(active_low), pull_(pull) {}

bool MockGpioLine::level_of(LineDrive d) const {
  switch (d) {
    case LineDrive::driven_low:
      return false;
    case LineDrive::driven_high:
      return true;
    case LineDrive::released:
      return pull_ == LinePull::up;
  }
  return false;
}

Status MockGpioLine::set_active(bool active) {
  const bool high = active != active_low_;
  return apply(high ? LineDrive::driven_high : LineDrive::driven_low);
}

Status MockGpioLine::release() {
  return apply(LineDrive::released);
}

Status MockGpioLine::apply(LineDrive drive) {
  Listener listener;
  bool changed = false;
  bool new_level = false;
  TimePoint when;
  {
    std::lock_guard lock(mutex_);
    if (fail_next_ > 0) {
      --fail_next_;
      return make_error(ErrorKind::io, name_ + ": injected GPIO failure");
    }
    const bool old_level = level_of(drive_);
    drive_ = drive;
    new_level = level_of(drive_);
    when = clock_.now();
    edges_.push_back({when, drive, new_level});
    changed = new_level != old_level;
    listener = listener_;
  }
  if (changed && listener) listener(new_level, when);
  return {};
}

bool MockGpioLine::level() const {
  std::lock_guard lock(mutex_);
  return level_of(drive_);
}

LineDrive MockGpioLine::drive() const {
  std::lock_guard lock(mutex_);
  return drive_;
}

std::vector<GpioEdge> MockGpioLine::edges() const {
  std::lock_guard lock(mutex_);
  return edges_;
}

void MockGpioLine::clear_edges() {
  std::lock_guard lock(mutex_);
  edges_.clear();
}

void MockGpioLine::set_listener(Listener listener) {
  std::lock_guard lock(mutex_);
  listener_ = std::move(listener);
}

void MockGpioLine::fail_next(std::size_t count) {
  std::lock_guard lock(mutex_);
  fail_next_ = count;
}

}  // namespace swarmloc::hal::mock
