#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "swarmloc/hal/hex.hpp"
#include "swarmloc/hal/mcp2221_i2c.hpp"
#include "swarmloc/hal/mock/mock_hid.hpp"
#include "swarmloc/hal/mock/mock_i2c.hpp"
#include "swarmloc/hal/mock/mock_mcp2221.hpp"

using namespace swarmloc::hal;
using namespace std::chrono_literals;
using swarmloc::hal::mock::HidReport;
using swarmloc::hal::mock::Mcp2221Emulator;
using swarmloc::hal::mock::MockHidDevice;
using swarmloc::hal::mock::MockHidEnumerator;
using swarmloc::hal::mock::MockI2cBus;
using swarmloc::hal::mock::RegisterFileTarget;

namespace {

struct Bridge {
  ManualClock clock;
  MockI2cBus downstream{clock, "behind-mcp2221"};
  RegisterFileTarget target{0x62, RegisterFileTarget::AutoIncrement::msb_flag};
  Mcp2221Emulator emu{downstream};
  MockHidDevice* hid = nullptr;
  std::unique_ptr<Mcp2221I2c> bus;
  Bridge() {
    downstream.attach(target);
    auto dev = emu.make_device();
    hid = dev.get();
    bus = std::make_unique<Mcp2221I2c>(std::move(dev), clock, "test");
  }
  std::vector<std::uint8_t> cmds() const {
    std::vector<std::uint8_t> c;
    for (const auto& r : hid->written()) c.push_back(r[0]);
    return c;
  }
};

HidReport prefix(const HidReport& r, std::size_t n) {
  return HidReport(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(n));
}

}  // namespace

TEST_CASE("mcp2221: speed divider is 12 MHz / f - 3") {
  CHECK(*Mcp2221I2c::speed_divider(100'000) == 117);
  CHECK(*Mcp2221I2c::speed_divider(400'000) == 27);
  auto bad = Mcp2221I2c::speed_divider(1'000'000);
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().message.find("1000000") != std::string::npos);
}

TEST_CASE("mcp2221: set_speed sends Status/Set Parameters with the divider") {
  Bridge b;
  REQUIRE(b.bus->set_speed_hz(400'000).ok());
  auto w = b.hid->written();
  REQUIRE(w.size() == 1);
  REQUIRE(w[0].size() == 64);
  CHECK(prefix(w[0], 5) == HidReport{0x10, 0x00, 0x00, 0x20, 0x1b});
  CHECK(b.emu.divider() == 27);
}

TEST_CASE(
    "mcp2221: a register write is one 0x90 report with length, 8-bit address and data, then a "
    "status poll") {
  Bridge b;
  REQUIRE(write_register(*b.bus, 0x62, 0x00, 0x04, 10ms).ok());
  auto w = b.hid->written();
  REQUIRE(w.size() == 2);
  CHECK(prefix(w[0], 7) == HidReport{0x90, 0x02, 0x00, 0xc4, 0x00, 0x04, 0x00});
  CHECK(w[1][0] == 0x10);
  CHECK(b.target.reg(0x00) == 0x04);
}

TEST_CASE("mcp2221: a STOP-separated read is 0x90 then 0x91 with the read address, then 0x40") {
  Bridge b;
  b.target.set_reg(0x0f, 0x01);
  b.target.set_reg(0x10, 0x2c);
  std::array<std::uint8_t, 2> out{};
  REQUIRE(read_registers(*b.bus, 0x62, 0x8f, out, 10ms, I2cFraming::stop_between).ok());
  CHECK(out == std::array<std::uint8_t, 2>{0x01, 0x2c});
  auto w = b.hid->written();
  REQUIRE(w.size() == 4);
  CHECK(prefix(w[0], 5) == HidReport{0x90, 0x01, 0x00, 0xc4, 0x8f});
  CHECK(w[1][0] == 0x10);
  CHECK(prefix(w[2], 4) == HidReport{0x91, 0x02, 0x00, 0xc5});
  CHECK(w[3][0] == 0x40);
  // On the wire behind the bridge: two transactions, no repeated START.
  auto log = b.downstream.log();
  REQUIRE(log.size() == 2);
  CHECK_FALSE(log[0].repeated_start);
}

TEST_CASE("mcp2221: a repeated-START read uses write-no-stop 0x94 and read 0x93") {
  Bridge b;
  b.target.set_reg(0x05, 0x77);
  std::array<std::uint8_t, 1> out{};
  REQUIRE(read_registers(*b.bus, 0x62, 0x05, out, 10ms, I2cFraming::repeated_start).ok());
  CHECK(out[0] == 0x77);
  CHECK(b.cmds() == std::vector<std::uint8_t>{0x94, 0x93, 0x40});
  auto log = b.downstream.log();
  REQUIRE(log.size() == 1);
  CHECK(log[0].repeated_start);
}

TEST_CASE("mcp2221: Get I2C Data is polled until the bytes are there") {
  Bridge b;
  b.target.set_reg(0x01, 0x20);
  b.emu.delay_read_data(3);
  auto v = read_register(*b.bus, 0x62, 0x01, 10ms, I2cFraming::stop_between);
  REQUIRE(v.ok());
  CHECK(*v == 0x20);
  const auto c = b.cmds();
  CHECK(std::count(c.begin(), c.end(), std::uint8_t{0x40}) == 4);
}

// Regression (found by fuzz/fuzz_mcp2221.cpp): a chip that keeps answering Get I2C Data with
// "read complete" but a data length of 0 made read_phase loop without ever checking its
// deadline. Now it polls at the poll interval and gives up at the deadline like any other
// not-ready answer.
TEST_CASE(
    "mcp2221: Get I2C Data answers with no bytes end in a timeout at the deadline, not a spin") {
  ManualClock clock;
  std::size_t polls = 0;
  auto dev = std::make_unique<MockHidDevice>(
      [&](std::span<const std::uint8_t> out) -> std::vector<HidReport> {
        HidReport r(64, 0);
        r[0] = out[0];
        if (out[0] == 0x40) {
          if (++polls > 10'000)
            return {};  // the old code never stopped: cut it off as a lost reply
          r[2] = 0x55;  // read complete ...
          r[3] = 0;     // ... with 0 data bytes
        }
        return {r};
      });
  Mcp2221I2c bus(std::move(dev), clock, "stuck");
  std::array<std::uint8_t, 2> out{0xff, 0xff};
  const auto t0 = clock.now();
  auto s = bus.transfer(0x62, {}, out, 10ms, I2cFraming::stop_between);
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().kind == ErrorKind::timeout);
  CHECK_THAT(s.error().message, Catch::Contains("0 of 2 bytes"));
  CHECK(polls < 100);  // 10 ms / 200 us poll interval, plus the first poll
  CHECK(clock.now() - t0 >= 10ms);
  CHECK(out == std::array<std::uint8_t, 2>{0, 0});
}

TEST_CASE("mcp2221: an address NACK is a nack error and the engine is cancelled") {
  Bridge b;
  auto s = write_register(*b.bus, 0x30, 0x00, 0x01, 10ms);
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().kind == ErrorKind::nack);
  CHECK(s.error().message.find("0x30") != std::string::npos);
  CHECK(b.emu.cancels() == 1);
  std::array<std::uint8_t, 1> out{0xff};
  auto r = b.bus->transfer(0x30, {}, out, 10ms, I2cFraming::stop_between);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == ErrorKind::nack);
  CHECK(out[0] == 0);
  // The bridge still works for the right address afterwards.
  CHECK(write_register(*b.bus, 0x62, 0x00, 0x01, 10ms).ok());
}

TEST_CASE("mcp2221: a stale reply to an earlier command is skipped") {
  Bridge b;
  HidReport stale(64, 0);
  stale[0] = 0x40;
  b.hid->queue_input(stale);
  REQUIRE(write_register(*b.bus, 0x62, 0x02, 0x80, 10ms).ok());
  CHECK(b.target.reg(0x02) == 0x80);
}

TEST_CASE("mcp2221: a lost reply is a timeout naming the command") {
  Bridge b;
  b.hid->drop_replies(1);
  auto s = write_register(*b.bus, 0x62, 0x02, 0x80, 10ms);
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().kind == ErrorKind::timeout);
  CHECK(s.error().message.find("0x90") != std::string::npos);
}

TEST_CASE("mcp2221: a disconnected bridge reports disconnected") {
  Bridge b;
  b.hid->disconnect();
  auto s = write_register(*b.bus, 0x62, 0x02, 0x80, 10ms);
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().kind == ErrorKind::disconnected);
}

TEST_CASE("mcp2221: writes longer than 60 bytes go out in chunks carrying the total length") {
  Bridge b;
  std::vector<std::uint8_t> data(70);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::uint8_t>(i);
  data[0] = 0x80;  // register pointer 0 with auto-increment
  REQUIRE(b.bus->transfer(0x62, data, {}, 10ms, I2cFraming::stop_between).ok());
  auto w = b.hid->written();
  std::vector<HidReport> writes;
  for (auto& r : w)
    if (r[0] == 0x90) writes.push_back(r);
  REQUIRE(writes.size() == 2);
  CHECK(prefix(writes[0], 4) == HidReport{0x90, 70, 0, 0xc4});
  CHECK(prefix(writes[1], 4) == HidReport{0x90, 70, 0, 0xc4});
  CHECK(writes[1][4] == 60);
  CHECK(b.target.reg(0) == 1);
  CHECK(b.target.reg(68) == 69);
}

TEST_CASE("mcp2221: status decodes the engine state, divider and line levels") {
  Bridge b;
  auto s = b.bus->status();
  REQUIRE(s.ok());
  CHECK(s->i2c_state == 0);
  CHECK(s->divider == 117);
  CHECK(s->scl_high);
  CHECK(s->sda_high);
  CHECK_FALSE(s->address_nack);
}

namespace {

struct FakeSysfs {
  std::filesystem::path root;
  FakeSysfs() {
    root = std::filesystem::temp_directory_path() /
           ("swarmloc-sysfs-" + std::to_string(reinterpret_cast<std::uintptr_t>(this)));
    std::filesystem::remove_all(root);
  }
  ~FakeSysfs() { std::filesystem::remove_all(root); }
  void bind(const std::string& id) {
    std::filesystem::create_directories(root / "bus/hid/drivers/mcp2221" / id);
    std::ofstream(root / "bus/hid/drivers/mcp2221/unbind") << "";
  }
  void adapter(const std::string& dev, const std::string& name) {
    std::filesystem::create_directories(root / "bus/i2c/devices" / dev);
    std::ofstream(root / "bus/i2c/devices" / dev / "name") << name << "\n";
  }
};

}  // namespace

TEST_CASE("mcp2221: a bound hid-mcp2221 driver is detected and explained") {
  FakeSysfs fs;
  CHECK(find_mcp2221_kernel_bindings(fs.root).empty());
  fs.bind("0003:04D8:00DD.0004");
  fs.adapter("i2c-7", "MCP2221 usb-i2c bridge");
  fs.adapter("i2c-1", "Synopsys DesignWare I2C adapter");
  auto b = find_mcp2221_kernel_bindings(fs.root);
  REQUIRE(b.size() == 1);
  CHECK(b[0].hid_id == "0003:04D8:00DD.0004");
  CHECK(b[0].i2c_devices == std::vector<std::string>{"/dev/i2c-7"});
  const std::string text = explain_mcp2221_kernel_bindings(b);
  CHECK(text.find("--bus /dev/i2c-7") != std::string::npos);
  CHECK(text.find("unbind") != std::string::npos);
  CHECK(text.find("blacklist hid_mcp2221") != std::string::npos);

  ManualClock clock;
  MockHidEnumerator none;
  auto opened = open_mcp2221(none, clock, {}, fs.root);
  REQUIRE_FALSE(opened.ok());
  CHECK(opened.error().kind == ErrorKind::not_found);
  CHECK(opened.error().message.find("--bus /dev/i2c-7") != std::string::npos);
}

TEST_CASE("mcp2221: open picks the device by serial and refuses to guess among several") {
  ManualClock clock;
  MockI2cBus downstream(clock);
  Mcp2221Emulator emu(downstream);
  MockHidEnumerator hid;
  for (const char* sn : {"A1", "B2"}) {
    HidDeviceInfo info;
    info.path = std::string("/dev/hidraw-") + sn;
    info.vendor_id = kMcp2221Vid;
    info.product_id = kMcp2221Pid;
    info.serial = sn;
    info.interface_number = 2;
    hid.add(info, [&] { return std::unique_ptr<HidDevice>(emu.make_device()); });
  }
  auto one = open_mcp2221(hid, clock, "B2", "/nonexistent");
  REQUIRE(one.ok());
  CHECK((*one)->describe().find("B2") != std::string::npos);
  auto any = open_mcp2221(hid, clock, {}, "/nonexistent");
  REQUIRE_FALSE(any.ok());
  CHECK(any.error().message.find("A1") != std::string::npos);
  auto missing = open_mcp2221(hid, clock, "C3", "/nonexistent");
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().message.find("C3") != std::string::npos);
}

TEST_CASE("mock HID: records written reports, answers through the responder, fails on demand") {
  MockHidDevice dev([](std::span<const std::uint8_t> r) {
    return std::vector<HidReport>{HidReport{r[0], 0x99}};
  });
  std::array<std::uint8_t, 2> report{0x12, 0x34};
  REQUIRE(dev.write(report).ok());
  std::array<std::uint8_t, 64> in{};
  auto n = dev.read(in, 1ms);
  REQUIRE(n.ok());
  CHECK(*n == 2);
  CHECK(in[1] == 0x99);
  CHECK(dev.written().size() == 1);
  auto none = dev.read(in, 1ms);
  REQUIRE_FALSE(none.ok());
  CHECK(none.error().kind == ErrorKind::timeout);
  dev.fail_next_write();
  CHECK_FALSE(dev.write(report).ok());
  CHECK(dev.write(report).ok());
}

TEST_CASE("mcp2221: a NACK shown only in the engine state byte is a nack at once, not a timeout") {
  Bridge b;
  b.emu.nack_in_state_only(true);
  const auto t0 = b.clock.now();
  auto s = write_register(*b.bus, 0x30, 0x00, 0x01, 50ms);
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().kind == ErrorKind::nack);
  CHECK_THAT(s.error().message, Catch::Contains("0x30 not acknowledged"));
  CHECK(b.clock.now() - t0 < 5ms);  // not the 50 ms deadline waited out
  CHECK(b.emu.cancels() == 1);      // the engine freed for the next transfer
  CHECK(write_register(*b.bus, 0x62, 0x00, 0x01, 10ms).ok());
}

TEST_CASE("mcp2221: the engine's own time-outs are reported at once, naming the state") {
  for (const std::uint8_t state :
       {std::uint8_t{0x12}, std::uint8_t{0x23}, std::uint8_t{0x44}, std::uint8_t{0x62}}) {
    Bridge b;
    b.emu.fail_next_write(state);
    const auto t0 = b.clock.now();
    auto s = write_register(*b.bus, 0x62, 0x00, 0x04, 50ms);
    INFO((s.ok() ? std::string("ok") : s.error().message));
    REQUIRE_FALSE(s.ok());
    CHECK(s.error().kind == ErrorKind::timeout);
    CHECK_THAT(s.error().message, Catch::Contains("I2C engine reports a"));
    CHECK_THAT(s.error().message, Catch::Contains(hex_byte(state)));
    CHECK(b.clock.now() - t0 < 5ms);
    CHECK(b.emu.cancels() == 1);
    CHECK(write_register(*b.bus, 0x62, 0x00, 0x04, 10ms).ok());
  }
}

TEST_CASE("mcp2221: a read request refused as busy is offered again, as the kernel retries") {
  Bridge b;
  b.target.set_reg(0x0f, 0x12);
  b.target.set_reg(0x10, 0x34);
  b.emu.busy_read_requests(3);
  std::array<std::uint8_t, 1> reg{0x8f};
  std::array<std::uint8_t, 2> out{};
  auto s = b.bus->transfer(0x62, reg, out, 20ms, I2cFraming::repeated_start);
  INFO((s.ok() ? std::string("ok") : s.error().message));
  REQUIRE(s.ok());
  CHECK(out == std::array<std::uint8_t, 2>{0x12, 0x34});
  CHECK(b.emu.cancels() == 0);
  // Refused past the deadline: a busy error, and the engine is cancelled.
  b.emu.busy_read_requests(1000);
  auto t = b.bus->transfer(0x62, reg, out, 5ms, I2cFraming::repeated_start);
  REQUIRE_FALSE(t.ok());
  CHECK(t.error().kind == ErrorKind::busy);
  CHECK(b.emu.cancels() == 1);
}

TEST_CASE("mcp2221: an address probe sends no zero-length write and tells ACK from NACK") {
  Bridge b;
  CHECK(b.bus->transfer(0x62, {}, {}, 10ms, I2cFraming::stop_between).ok());
  auto absent = b.bus->transfer(0x30, {}, {}, 10ms, I2cFraming::stop_between);
  REQUIRE_FALSE(absent.ok());
  CHECK(absent.error().kind == ErrorKind::nack);
  for (const auto len : b.emu.write_lengths()) CHECK(len > 0);
  CHECK(b.target.reg(0x00) == 0);  // the probe changed no register
}
