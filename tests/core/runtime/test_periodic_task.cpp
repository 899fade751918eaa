// The runtime's fixed-rate tasks: due on time, and a late one skips instead of bursting.
#include <catch2/catch.hpp>

#include "swarmloc/runtime/periodic_task.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;

TEST_CASE("periodic task: 1/hz as the clock's duration") {
  CHECK(runtime::period_of(20.0) == 50ms);
  CHECK(runtime::period_of(100.0) == 10ms);
}

TEST_CASE("periodic task: due from its start, then once a period") {
  const hal::TimePoint t0 = hal::TimePoint{} + 1s;
  runtime::PeriodicTask task(10ms);
  task.start_at(t0);
  CHECK_FALSE(task.take(t0 - 1ms));
  CHECK(task.take(t0));
  CHECK(task.next() == t0 + 10ms);
  CHECK_FALSE(task.take(t0 + 9ms));
  CHECK(task.take(t0 + 12ms));  // a little late: the next stays on the grid
  CHECK(task.next() == t0 + 20ms);
}

TEST_CASE(
    "periodic task: one that fell more than a period behind runs once and resumes a period later") {
  const hal::TimePoint t0 = hal::TimePoint{} + 1s;
  runtime::PeriodicTask task(10ms);
  task.start_at(t0);
  REQUIRE(task.take(t0));
  CHECK(task.take(t0 + 55ms));
  CHECK(task.next() == t0 + 65ms);  // not t0 + 20ms: no burst of the missed runs
  CHECK_FALSE(task.take(t0 + 60ms));
}
