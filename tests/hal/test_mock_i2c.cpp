#include <array>
#include <catch2/catch.hpp>

#include "swarmloc/hal/mock/mock_i2c.hpp"

using namespace swarmloc::hal;
using namespace std::chrono_literals;
using swarmloc::hal::mock::I2cBusFault;
using swarmloc::hal::mock::MockI2cBus;
using swarmloc::hal::mock::RegisterFileTarget;

namespace {

// A register file that records the framing it saw.
class RecordingTarget final : public RegisterFileTarget {
 public:
  using RegisterFileTarget::RegisterFileTarget;
  bool last_write_had_stop = true;
  bool last_read_after_sr = false;
  Status on_write(std::uint8_t a, std::span<const std::uint8_t> b, bool stop) override {
    last_write_had_stop = stop;
    return RegisterFileTarget::on_write(a, b, stop);
  }
  Status on_read(std::uint8_t a, std::span<std::uint8_t> out, bool sr) override {
    last_read_after_sr = sr;
    return RegisterFileTarget::on_read(a, out, sr);
  }
};

}  // namespace

TEST_CASE("mock I2C: an address nobody answers NACKs and is logged as such") {
  ManualClock clock;
  MockI2cBus bus(clock);
  std::array<std::uint8_t, 1> out{0xaa};
  auto s = read_registers(bus, 0x62, 0x01, out, 1ms, I2cFraming::repeated_start);
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().kind == ErrorKind::nack);
  CHECK(s.error().message.find("0x62") != std::string::npos);
  CHECK(out[0] == 0);  // never leaves data that looks valid
  auto log = bus.log();
  REQUIRE(log.size() == 1);
  CHECK(log[0].error == ErrorKind::nack);
}

TEST_CASE("mock I2C: register writes and reads reach the target at its address") {
  ManualClock clock;
  MockI2cBus bus(clock);
  RecordingTarget t(0x40);
  bus.attach(0x40, t);
  REQUIRE(write_register(bus, 0x40, 0x10, 0x5a, 1ms).ok());
  CHECK(t.reg(0x10) == 0x5a);
  auto v = read_register(bus, 0x40, 0x10, 1ms, I2cFraming::stop_between);
  REQUIRE(v.ok());
  CHECK(*v == 0x5a);
  CHECK_FALSE(read_register(bus, 0x41, 0x10, 1ms, I2cFraming::repeated_start).ok());
}

TEST_CASE("mock I2C: the log distinguishes a repeated START from a STOP between") {
  ManualClock clock;
  MockI2cBus bus(clock);
  RecordingTarget t(0x40);
  t.set_reg(0x0f, 0x01);
  t.set_reg(0x10, 0x2c);
  bus.attach(0x40, t);
  std::array<std::uint8_t, 2> out{};
  REQUIRE(read_registers(bus, 0x40, 0x0f, out, 1ms, I2cFraming::repeated_start).ok());
  CHECK_FALSE(t.last_write_had_stop);
  CHECK(t.last_read_after_sr);
  REQUIRE(read_registers(bus, 0x40, 0x0f, out, 1ms, I2cFraming::stop_between).ok());
  CHECK(t.last_write_had_stop);
  CHECK_FALSE(t.last_read_after_sr);
  auto log = bus.log_strings();
  REQUIRE(log.size() == 2);
  CHECK(log[0] == "W 40 [0f] Sr R 40 [01 2c] P");
  CHECK(log[1] == "W 40 [0f] P R 40 [01 2c] P");
  CHECK(bus.log()[0].repeated_start);
  CHECK_FALSE(bus.log()[1].repeated_start);
}

TEST_CASE("mock I2C: injected faults hit the chosen address after the skipped transfers") {
  ManualClock clock;
  MockI2cBus bus(clock);
  RecordingTarget a(0x40), b(0x50);
  bus.attach(0x40, a);
  bus.attach(0x50, b);
  bus.inject(I2cBusFault{ErrorKind::timeout, 0x40, 1, 2});
  CHECK(write_register(bus, 0x40, 0, 1, 1ms).ok());  // skipped
  CHECK(write_register(bus, 0x50, 0, 1, 1ms).ok());  // other address untouched
  auto f1 = write_register(bus, 0x40, 0, 2, 1ms);
  auto f2 = write_register(bus, 0x40, 0, 3, 1ms);
  REQUIRE_FALSE(f1.ok());
  REQUIRE_FALSE(f2.ok());
  CHECK(f1.error().kind == ErrorKind::timeout);
  CHECK(write_register(bus, 0x40, 0, 4, 1ms).ok());  // fault used up
  CHECK(a.reg(0) == 4);
}

TEST_CASE("mock I2C: register file auto-increments only when the pointer's MSB asks") {
  ManualClock clock;
  MockI2cBus bus(clock);
  RegisterFileTarget t(0x62, RegisterFileTarget::AutoIncrement::msb_flag);
  t.set_reg(0x0f, 0x03);
  t.set_reg(0x10, 0xe8);
  bus.attach(t);
  std::array<std::uint8_t, 2> out{};
  REQUIRE(read_registers(bus, 0x62, 0x8f, out, 1ms, I2cFraming::stop_between).ok());
  CHECK(out == std::array<std::uint8_t, 2>{0x03, 0xe8});
  REQUIRE(read_registers(bus, 0x62, 0x0f, out, 1ms, I2cFraming::stop_between).ok());
  CHECK(out == std::array<std::uint8_t, 2>{0x03, 0x03});
}

TEST_CASE("mock I2C: read-only registers ignore writes and count them") {
  ManualClock clock;
  MockI2cBus bus(clock);
  RegisterFileTarget t(0x62);
  t.set_writable(0x01, false);
  t.set_reg(0x01, 0x20);
  bus.attach(t);
  REQUIRE(write_register(bus, 0x62, 0x01, 0xff, 1ms).ok());
  CHECK(t.reg(0x01) == 0x20);
  CHECK(t.ignored_writes() == 1);
}

TEST_CASE("mock I2C: two targets answering one address are a reported conflict") {
  ManualClock clock;
  MockI2cBus bus(clock);
  RegisterFileTarget a(0x62), b(0x62);
  bus.attach(a);
  bus.attach(b);
  auto s = write_register(bus, 0x62, 0, 0, 1ms);
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().kind == ErrorKind::protocol);
  bus.detach(b);
  CHECK(write_register(bus, 0x62, 0, 0, 1ms).ok());
}

TEST_CASE("mock I2C: with a bus speed set, transfers take wire time on the clock") {
  ManualClock clock;
  MockI2cBus bus(clock);
  RegisterFileTarget t(0x62);
  bus.attach(t);
  bus.set_bus_speed_hz(100'000);
  const auto t0 = clock.now();
  REQUIRE(write_register(bus, 0x62, 0x00, 0x04, 1ms).ok());
  // 1 phase: 11 bit times for START/address/STOP + 2 bytes x 9 = 29 bits at 10 us.
  CHECK(clock.now() - t0 == 290us);
}

TEST_CASE("mock I2C: bad arguments are refused with a message") {
  ManualClock clock;
  MockI2cBus bus(clock);
  auto s = write_register(bus, 0x80, 0, 0, 1ms);
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().kind == ErrorKind::invalid_argument);
  auto z = write_register(bus, 0x10, 0, 0, 0ms);
  REQUIRE_FALSE(z.ok());
  CHECK(z.error().kind == ErrorKind::invalid_argument);
}
