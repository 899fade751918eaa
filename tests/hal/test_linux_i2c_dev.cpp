// The i2c-dev backend through its kernel seam: what reaches I2C_RDWR, and what comes back.
#include <catch2/catch.hpp>
#include <cerrno>
#include <deque>
#include <vector>

#include "swarmloc/hal/linux/i2c_dev.hpp"

using namespace swarmloc::hal;
using namespace swarmloc::hal::sys;
using namespace std::chrono_literals;

namespace {

struct Recorded {
  std::uint8_t addr7;
  bool read;
  std::vector<std::uint8_t> written;  // for writes
  std::size_t length;
};

struct KernelLog {
  std::vector<std::vector<Recorded>> transactions;  // one entry per I2C_RDWR call
  std::deque<int> fail_errno;                       // errno for the next rdwr calls (0 = ok)
  std::uint8_t read_fill = 0xA5;
};

class FakeKernel final : public I2cDevKernel {
 public:
  FakeKernel(KernelLog& log, unsigned long funcs) : log_(log), funcs_(funcs) {}
  Result<unsigned long> functionality() override { return funcs_; }
  Status rdwr(std::span<const I2cMessage> messages) override {
    std::vector<Recorded> t;
    for (const auto& m : messages)
      t.push_back({m.addr7, m.read,
                   m.read ? std::vector<std::uint8_t>{}
                          : std::vector<std::uint8_t>(m.data.begin(), m.data.end()),
                   m.data.size()});
    log_.transactions.push_back(t);
    if (!log_.fail_errno.empty()) {
      const int err = log_.fail_errno.front();
      log_.fail_errno.pop_front();
      if (err != 0) {
        // A failing adapter may have clobbered the buffer half-way.
        for (const auto& m : messages)
          if (m.read && !m.data.empty()) m.data[0] = 0x42;
        return errno_error("I2C_RDWR", err);
      }
    }
    for (const auto& m : messages)
      if (m.read)
        for (auto& b : m.data) b = log_.read_fill++;
    return {};
  }
  [[nodiscard]] std::string path() const override { return "/dev/i2c-fake"; }

 private:
  KernelLog& log_;
  unsigned long funcs_;
};

std::unique_ptr<I2cBus> make_bus(KernelLog& log,
                                 unsigned long funcs = kI2cFuncI2c | kI2cFuncSmbusQuick) {
  auto bus = make_i2c_dev_bus(std::make_unique<FakeKernel>(log, funcs));
  REQUIRE(bus.ok());
  return std::move(bus).value();
}

}  // namespace

TEST_CASE("a repeated-start read is one I2C_RDWR with a write and a read message") {
  KernelLog log;
  auto bus = make_bus(log);
  std::array<std::uint8_t, 2> out{};
  REQUIRE(read_registers(*bus, 0x62, 0x8f, out, 20ms, I2cFraming::repeated_start).ok());
  REQUIRE(log.transactions.size() == 1);
  const auto& t = log.transactions[0];
  REQUIRE(t.size() == 2);
  CHECK(t[0].addr7 == 0x62);
  CHECK_FALSE(t[0].read);
  CHECK(t[0].written == std::vector<std::uint8_t>{0x8f});
  CHECK(t[1].addr7 == 0x62);
  CHECK(t[1].read);
  CHECK(t[1].length == 2);
  CHECK(out == std::array<std::uint8_t, 2>{0xA5, 0xA6});
}

TEST_CASE("a stop-between read is two I2C_RDWR calls of one message each") {
  KernelLog log;
  auto bus = make_bus(log);
  std::array<std::uint8_t, 2> out{};
  REQUIRE(read_registers(*bus, 0x62, 0x8f, out, 20ms, I2cFraming::stop_between).ok());
  REQUIRE(log.transactions.size() == 2);
  REQUIRE(log.transactions[0].size() == 1);
  CHECK_FALSE(log.transactions[0][0].read);
  CHECK(log.transactions[0][0].written == std::vector<std::uint8_t>{0x8f});
  REQUIRE(log.transactions[1].size() == 1);
  CHECK(log.transactions[1][0].read);
  CHECK(log.transactions[1][0].length == 2);
  CHECK(out == std::array<std::uint8_t, 2>{0xA5, 0xA6});
}

TEST_CASE("a register write is a single write message, whatever the framing") {
  KernelLog log;
  auto bus = make_bus(log);
  REQUIRE(write_register(*bus, 0x62, 0x00, 0x04, 20ms).ok());
  REQUIRE(log.transactions.size() == 1);
  REQUIRE(log.transactions[0].size() == 1);
  CHECK(log.transactions[0][0].written == std::vector<std::uint8_t>{0x00, 0x04});
  std::array<std::uint8_t, 3> out{};
  REQUIRE(bus->transfer(0x62, {}, out, 20ms, I2cFraming::stop_between).ok());  // read only
  REQUIRE(log.transactions.size() == 2);
  REQUIRE(log.transactions[1].size() == 1);
  CHECK(log.transactions[1][0].read);
}

TEST_CASE("reserved and out-of-range I2C addresses are refused before the bus is touched") {
  KernelLog log;
  auto bus = make_bus(log);
  std::array<std::uint8_t, 1> out{};
  for (const std::uint8_t bad : {0x00, 0x02, 0x78, 0x7f, 0x80, 0xff}) {
    auto r = bus->transfer(bad, {}, out, 10ms, I2cFraming::stop_between);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().kind == ErrorKind::invalid_argument);
    CHECK_THAT(r.error().message, Catch::Contains("0x03..0x77"));
  }
  CHECK(log.transactions.empty());
  CHECK(bus->transfer(0x03, {}, out, 10ms, I2cFraming::stop_between).ok());
  CHECK(bus->transfer(0x77, {}, out, 10ms, I2cFraming::stop_between).ok());
}

TEST_CASE("an unacknowledged address is a nack naming the bus and the address") {
  KernelLog log;
  auto bus = make_bus(log);
  std::array<std::uint8_t, 2> out{};
  for (const int err : {ENXIO, EREMOTEIO}) {
    log.fail_errno.push_back(err);
    auto r = read_registers(*bus, 0x62, 0x8f, out, 20ms, I2cFraming::repeated_start);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().kind == ErrorKind::nack);
    CHECK(r.error().sys_errno == err);
    CHECK_THAT(r.error().message, Catch::Contains("/dev/i2c-fake") && Catch::Contains("0x62"));
    CHECK(out == std::array<std::uint8_t, 2>{0, 0});  // the clobbered byte is wiped
  }
}

TEST_CASE("errno from I2C_RDWR maps to timeout, busy and disconnected") {
  KernelLog log;
  auto bus = make_bus(log);
  std::array<std::uint8_t, 1> out{};
  const std::vector<std::pair<int, ErrorKind>> cases{{ETIMEDOUT, ErrorKind::timeout},
                                                     {EAGAIN, ErrorKind::busy},
                                                     {ENODEV, ErrorKind::disconnected},
                                                     {EIO, ErrorKind::io}};
  for (const auto& [err, kind] : cases) {
    log.fail_errno.push_back(err);
    auto r = bus->transfer(0x62, {}, out, 20ms, I2cFraming::stop_between);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().kind == kind);
  }
}

TEST_CASE("a failed pointer write in stop-between framing skips the read") {
  KernelLog log;
  auto bus = make_bus(log);
  log.fail_errno.push_back(ENXIO);
  std::array<std::uint8_t, 2> out{};
  auto r = read_registers(*bus, 0x62, 0x8f, out, 20ms, I2cFraming::stop_between);
  REQUIRE_FALSE(r.ok());
  CHECK(log.transactions.size() == 1);
  CHECK_THAT(r.error().message, Catch::Contains("stop between"));
}

TEST_CASE("a transfer's timeout is the caller's: any positive one gives the same single I2C_RDWR") {
  KernelLog log;
  auto bus = make_bus(log);
  std::array<std::uint8_t, 1> out{};
  REQUIRE(bus->transfer(0x62, {}, out, 25ms, I2cFraming::stop_between).ok());
  REQUIRE(bus->transfer(0x62, {}, out, 1ms, I2cFraming::stop_between).ok());
  CHECK(log.transactions.size() == 2);  // the seam has no adapter-wide I2C_TIMEOUT to touch
  auto zero = bus->transfer(0x62, {}, out, 0ms, I2cFraming::stop_between);
  REQUIRE_FALSE(zero.ok());
  CHECK(zero.error().kind == ErrorKind::invalid_argument);
  CHECK(log.transactions.size() == 2);
}

TEST_CASE("an SMBus-only adapter is refused at open") {
  KernelLog log;
  auto bus = make_i2c_dev_bus(std::make_unique<FakeKernel>(log, kI2cFuncSmbusQuick));
  REQUIRE_FALSE(bus.ok());
  CHECK(bus.error().kind == ErrorKind::unsupported);
  CHECK_THAT(bus.error().message,
             Catch::Contains("SMBus-only") && Catch::Contains("/dev/i2c-fake"));
}

TEST_CASE("an address-only probe needs SMBus quick support, oversize messages are refused") {
  KernelLog log;
  auto bus = make_bus(log, kI2cFuncI2c);
  auto probe = bus->transfer(0x62, {}, {}, 10ms, I2cFraming::stop_between);
  REQUIRE_FALSE(probe.ok());
  CHECK(probe.error().kind == ErrorKind::unsupported);
  std::vector<std::uint8_t> big(kI2cDevMaxMessageBytes + 1);
  auto r = bus->transfer(0x62, {}, big, 10ms, I2cFraming::stop_between);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == ErrorKind::invalid_argument);
  CHECK(log.transactions.empty());

  KernelLog log2;
  auto quick = make_bus(log2);
  REQUIRE(quick->transfer(0x62, {}, {}, 10ms, I2cFraming::stop_between).ok());
  REQUIRE(log2.transactions.size() == 1);
  CHECK(log2.transactions[0][0].length == 0);
}

TEST_CASE("opening an i2c-dev node that is not one gives an error naming it") {
  auto missing = open_i2c_dev("/dev/i2c-swarmloc-none");
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().kind == ErrorKind::not_found);
  CHECK_THAT(missing.error().message,
             Catch::Contains("/dev/i2c-swarmloc-none") && Catch::Contains("i2c-dev"));
  auto not_i2c = open_i2c_dev("/dev/null");
  REQUIRE_FALSE(not_i2c.ok());
  CHECK(not_i2c.error().kind == ErrorKind::unsupported);
  CHECK_THAT(not_i2c.error().message, Catch::Contains("/dev/null"));
  CHECK(open_i2c_dev("").error().kind == ErrorKind::invalid_argument);
}
