#include <catch2/catch.hpp>
#include <vector>

#include "swarmloc/hal/mock/mock_gpio.hpp"

using namespace swarmloc::hal;
using namespace std::chrono_literals;
using swarmloc::hal::mock::LineDrive;
using swarmloc::hal::mock::LinePull;
using swarmloc::hal::mock::MockGpioLine;

TEST_CASE("mock GPIO: a released line takes the level of its pull") {
  ManualClock clock;
  MockGpioLine up(clock, "up", false, LinePull::up);
  MockGpioLine floating(clock, "floating", false, LinePull::none);
  CHECK(up.level());
  CHECK_FALSE(floating.level());
  REQUIRE(up.set_active(false).ok());
  CHECK_FALSE(up.level());
  REQUIRE(up.release().ok());
  CHECK(up.level());
  CHECK(up.drive() == LineDrive::released);
}

TEST_CASE("mock GPIO: edges carry clock timestamps and the listener sees only level changes") {
  ManualClock clock;
  MockGpioLine line(clock);
  std::vector<std::pair<bool, TimePoint>> seen;
  line.set_listener([&](bool level, TimePoint t) { seen.emplace_back(level, t); });
  const auto t0 = clock.now();
  REQUIRE(line.set_active(true).ok());  // released(pull-up high) -> high: no change
  clock.advance(5ms);
  REQUIRE(line.set_active(false).ok());
  clock.advance(20ms);
  REQUIRE(line.release().ok());
  auto edges = line.edges();
  REQUIRE(edges.size() == 3);
  CHECK(edges[1].time == t0 + 5ms);
  CHECK(edges[1].drive == LineDrive::driven_low);
  REQUIRE(seen.size() == 2);
  CHECK_FALSE(seen[0].first);
  CHECK(seen[0].second == t0 + 5ms);
  CHECK(seen[1].first);
  CHECK(seen[1].second == t0 + 25ms);
}

TEST_CASE("mock GPIO: an active-low line inverts the logical value") {
  ManualClock clock;
  MockGpioLine line(clock, "n", true, LinePull::none);
  REQUIRE(line.set_active(true).ok());
  CHECK_FALSE(line.level());
  REQUIRE(line.set_active(false).ok());
  CHECK(line.level());
}

TEST_CASE("mock GPIO: injected failures are errors and change nothing") {
  ManualClock clock;
  MockGpioLine line(clock);
  line.fail_next();
  auto s = line.set_active(false);
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().kind == ErrorKind::io);
  CHECK(line.level());
  CHECK(line.edges().empty());
  CHECK(line.set_active(false).ok());
}
