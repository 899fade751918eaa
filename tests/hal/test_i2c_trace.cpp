// The I2C trace decorator: every transfer through it is reported with address, bytes,
// framing and result, whatever the bus underneath.
#include <catch2/catch.hpp>

#include <array>
#include <sstream>
#include <vector>

#include "swarmloc/hal/i2c_trace.hpp"
#include "swarmloc/hal/mock/mock_i2c.hpp"

using namespace swarmloc::hal;
using namespace std::chrono_literals;

TEST_CASE("traced I2C transfers show address, bytes written and read, framing and NACKs") {
  ManualClock clock;
  mock::MockI2cBus inner(clock);
  mock::RegisterFileTarget target(0x62, mock::RegisterFileTarget::AutoIncrement::msb_flag);
  target.set_reg(0x0f, 0x01);
  target.set_reg(0x10, 0x2c);
  inner.attach(target);
  std::vector<std::string> lines;
  TracingI2cBus bus(inner, clock, [&](const I2cTraceEvent& e) { lines.push_back(describe(e)); });
  CHECK(bus.describe() == inner.describe());

  REQUIRE(write_register(bus, 0x62, 0x00, 0x04, 10ms).ok());
  std::array<std::uint8_t, 2> d{};
  REQUIRE(read_registers(bus, 0x62, 0x8f, d, 10ms, I2cFraming::stop_between).ok());
  REQUIRE(read_registers(bus, 0x62, 0x8f, d, 10ms, I2cFraming::repeated_start).ok());
  REQUIRE(bus.transfer(0x62, {}, {}, 10ms, I2cFraming::stop_between).ok());
  CHECK_FALSE(bus.transfer(0x10, {}, d, 10ms, I2cFraming::stop_between).ok());

  REQUIRE(lines.size() == 5);
  CHECK(lines[0] == "0x62 W [00 04] P");
  CHECK(lines[1] == "0x62 W [8f] P R [01 2c] P");
  CHECK(lines[2] == "0x62 W [8f] Sr R [01 2c] P");
  CHECK(lines[3] == "0x62 W [] P");
  CHECK(lines[4].rfind("0x10 R (2 bytes) nack: ", 0) == 0);
}

TEST_CASE("the printing hook stamps each transfer in seconds since the origin") {
  ManualClock clock;
  mock::MockI2cBus inner(clock);
  std::ostringstream out;
  const TimePoint origin = clock.now();
  TracingI2cBus bus(inner, clock, print_i2c_trace(out, origin));
  clock.advance(1500us);
  CHECK_FALSE(bus.transfer(0x40, {}, {}, 10ms, I2cFraming::stop_between).ok());
  CHECK(out.str().rfind("   0.001500 i2c 0x40 W [] nack: ", 0) == 0);
}
