#include <catch2/catch.hpp>
#include <thread>

#include "swarmloc/hal/clock.hpp"

using namespace swarmloc::hal;
using namespace std::chrono_literals;

TEST_CASE("a manual clock moves only when told, and only forward") {
  ManualClock clock;
  const auto t0 = clock.now();
  CHECK(clock.now() == t0);
  clock.advance(5ms);
  CHECK(clock.now() - t0 == 5ms);
  clock.sleep_until(t0 + 20ms);
  CHECK(clock.now() - t0 == 20ms);
  clock.advance_to(t0 + 1ms);  // the past: no effect
  CHECK(clock.now() - t0 == 20ms);
  CHECK(clock.deadline_in(3ms) - t0 == 23ms);
}

TEST_CASE("a manual clock is safe to advance from several threads") {
  ManualClock clock;
  const auto t0 = clock.now();
  std::thread a([&] {
    for (int i = 0; i < 1000; ++i) clock.advance(1us);
  });
  std::thread b([&] {
    for (int i = 0; i < 1000; ++i) clock.advance(1us);
  });
  a.join();
  b.join();
  CHECK(clock.now() - t0 == 2000us);
}

TEST_CASE("the system clock is monotonic and sleeps until an absolute time") {
  auto& clock = SystemClock::instance();
  const auto t0 = clock.now();
  clock.sleep_until(t0 + 2ms);
  const auto t1 = clock.now();
  CHECK(t1 - t0 >= 2ms);
  CHECK(t1 - t0 < 500ms);  // generous: only catches a clock that ignores the deadline
}
