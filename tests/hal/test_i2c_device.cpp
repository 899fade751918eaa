// hal::I2cDevice: the bound handle a driver holds (address, framing and timeout set once).
#include <array>
#include <catch2/catch.hpp>

#include "swarmloc/hal/hex.hpp"
#include "swarmloc/hal/i2c.hpp"
#include "swarmloc/hal/mock/mock_i2c.hpp"

using namespace swarmloc::hal;
using namespace std::chrono_literals;
using swarmloc::hal::mock::I2cBusFault;
using swarmloc::hal::mock::MockI2cBus;
using swarmloc::hal::mock::RegisterFileTarget;

TEST_CASE("hex: one spelling for bytes, with and without the 0x prefix") {
  CHECK(hex_digits(0x00) == "00");
  CHECK(hex_digits(0x8f) == "8f");
  CHECK(hex_byte(0x62) == "0x62");
  CHECK(hex_byte(0xff) == "0xff");
}

TEST_CASE("I2C device: every read uses the framing it was bound to") {
  ManualClock clock;
  MockI2cBus bus(clock);
  RegisterFileTarget t(0x62);
  t.set_reg(0x01, 0x21);
  bus.attach(t);
  I2cDevice stop(bus, 0x62, I2cFraming::stop_between, 1ms);
  I2cDevice sr(bus, 0x62, I2cFraming::repeated_start, 1ms);
  REQUIRE(stop.read_register(0x01).value_or(0) == 0x21);
  REQUIRE(sr.read_register(0x01).value_or(0) == 0x21);
  std::array<std::uint8_t, 1> out{};
  const std::array<std::uint8_t, 1> pointer{0x01};
  REQUIRE(stop.transfer(pointer, out).ok());
  CHECK(bus.log_strings() == std::vector<std::string>{"W 62 [01] P R 62 [21] P",
                                                      "W 62 [01] Sr R 62 [21] P",
                                                      "W 62 [01] P R 62 [21] P"});
}

TEST_CASE("I2C device: a write is one [reg, value] burst at the current address") {
  ManualClock clock;
  MockI2cBus bus(clock);
  RegisterFileTarget t(0x52);
  bus.attach(t);
  I2cDevice dev(bus, 0x62, I2cFraming::stop_between, 1ms);
  dev.set_address(0x52);
  REQUIRE(dev.write_register(0x1c, 0x80).ok());
  CHECK(dev.address() == 0x52);
  CHECK(t.reg(0x1c) == 0x80);
  CHECK(bus.log_strings() == std::vector<std::string>{"W 52 [1c 80] P"});
}

TEST_CASE("I2C device: reads are retried as configured, writes never") {
  ManualClock clock;
  MockI2cBus bus(clock);
  RegisterFileTarget t(0x62);
  bus.attach(t);
  I2cDevice dev(bus, 0x62, I2cFraming::stop_between, 1ms);
  dev.set_read_retries(2);
  bus.inject(I2cBusFault{ErrorKind::nack, 0x62, 0, 2});
  CHECK(dev.read_register(0x01).ok());  // third attempt
  CHECK(bus.transfer_count() == 3);
  bus.inject(I2cBusFault{ErrorKind::nack, 0x62, 0, 3});
  CHECK_FALSE(dev.read_register(0x01).ok());  // three attempts, all refused
  bus.clear_faults();
  bus.inject(I2cBusFault{ErrorKind::nack, 0x62, 0, 1});
  const auto before = bus.transfer_count();
  CHECK_FALSE(dev.write_register(0x00, 0x04).ok());
  CHECK(bus.transfer_count() == before + 1);
}

TEST_CASE("I2C device: errors name the device, its address and the register") {
  ManualClock clock;
  MockI2cBus bus(clock);
  I2cDevice dev(bus, 0x62, I2cFraming::stop_between, 1ms, "LIDAR-Lite");
  auto r = dev.read_register(0x01);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == ErrorKind::nack);
  CHECK(r.error().message.rfind("LIDAR-Lite at 0x62: reading register 0x01: ", 0) == 0);
  auto w = dev.write_register(0x00, 0x04);
  REQUIRE_FALSE(w.ok());
  CHECK(w.error().message.rfind("LIDAR-Lite at 0x62: writing 0x04 to register 0x00: ", 0) == 0);
}
