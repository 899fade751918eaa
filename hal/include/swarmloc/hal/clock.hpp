// Time is passed in: drivers take a Clock& and never sample a global clock.
#pragma once

#include <atomic>
#include <chrono>

namespace swarmloc::hal {

// All swarmloc times are on the monotonic clock (CLOCK_MONOTONIC, which is also the clock
// of V4L2 buffer timestamps), so a kernel frame time and a Clock time compare directly.
using Duration = std::chrono::nanoseconds;
using TimePoint = std::chrono::time_point<std::chrono::steady_clock, Duration>;

class Clock {
 public:
  virtual ~Clock() = default;
  [[nodiscard]] virtual TimePoint now() const = 0;
  virtual void sleep_until(TimePoint t) = 0;
  void sleep_for(Duration d) { sleep_until(now() + d); }
  [[nodiscard]] TimePoint deadline_in(Duration d) const { return now() + d; }
};

// The real monotonic clock; sleep_until uses clock_nanosleep(TIMER_ABSTIME).
class SystemClock final : public Clock {
 public:
  [[nodiscard]] TimePoint now() const override;
  void sleep_until(TimePoint t) override;
  static SystemClock& instance();
};

// CLOCK_REALTIME as a Clock: the swarm's time base where a deployment keeps every machine's
// realtime clock disciplined (chrony, linuxptp) and the config says `time: {source: system}`.
// Its TimePoint is nanoseconds since the Unix epoch; it may step when an operator sets it.
class RealtimeClock final : public Clock {
 public:
  [[nodiscard]] TimePoint now() const override;
  void sleep_until(TimePoint t) override;
  static RealtimeClock& instance();
};

// A clock that only moves when told to: sleep_until() jumps straight to the target, so a
// simulation runs as fast as the CPU allows and tests are deterministic. Thread-safe.
class ManualClock final : public Clock {
 public:
  explicit ManualClock(TimePoint start = TimePoint{std::chrono::seconds{1}})
      : now_ns_(start.time_since_epoch().count()) {}
  [[nodiscard]] TimePoint now() const override { return TimePoint{Duration{now_ns_.load()}}; }
  void sleep_until(TimePoint t) override { advance_to(t); }
  void advance(Duration d) { now_ns_ += d.count(); }
  // Moves forward only: advancing to a time in the past leaves the clock where it is.
  void advance_to(TimePoint t);

 private:
  std::atomic<Duration::rep> now_ns_;
};

}  // namespace swarmloc::hal
