#include "swarmloc/hal/clock.hpp"

#include <cerrno>
#include <ctime>

namespace swarmloc::hal {

namespace {
// An absolute sleep on `clock`, restarted after signals.
void sleep_until_on(clockid_t clock, TimePoint t) {
  const auto ns = t.time_since_epoch().count();
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  while (clock_nanosleep(clock, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}
}  // namespace

TimePoint SystemClock::now() const {
  return std::chrono::time_point_cast<Duration>(std::chrono::steady_clock::now());
}

void SystemClock::sleep_until(TimePoint t) {
  // libstdc++'s steady_clock is CLOCK_MONOTONIC.
  sleep_until_on(CLOCK_MONOTONIC, t);
}

SystemClock& SystemClock::instance() {
  static SystemClock clock;
  return clock;
}

TimePoint RealtimeClock::now() const {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return TimePoint{Duration{static_cast<Duration::rep>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec}};
}

void RealtimeClock::sleep_until(TimePoint t) {
  sleep_until_on(CLOCK_REALTIME, t);
}

RealtimeClock& RealtimeClock::instance() {
  static RealtimeClock clock;
  return clock;
}

void ManualClock::advance_to(TimePoint t) {
  const auto target = t.time_since_epoch().count();
  auto cur = now_ns_.load();
  while (cur < target && !now_ns_.compare_exchange_weak(cur, target)) {
  }
}

}  // namespace swarmloc::hal
