// The FTDI latency-timer sysfs path, against a fake sysfs tree.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>

#include "swarmloc/hal/linux/serial_port.hpp"

using namespace swarmloc::hal;
using namespace swarmloc::hal::sys;
namespace fs = std::filesystem;

namespace {

struct FakeSysfs {
  FakeSysfs() {
    root = fs::temp_directory_path() / ("swarmloc_sysfs_" + std::to_string(::getpid()));
    fs::remove_all(root);
    fs::create_directories(root / "sys/bus/usb-serial/devices/ttyUSB7");
    fs::create_directories(root / "dev/swarmloc");
    std::ofstream(root / "dev/ttyUSB7") << "";
    std::ofstream(root / "dev/ttyACM0") << "";
    fs::create_symlink(root / "dev/ttyUSB7", root / "dev/swarmloc/dxl");
    write_latency("16\n");
  }
  ~FakeSysfs() { fs::remove_all(root); }
  void write_latency(const std::string& text) const {
    std::ofstream(root / "sys/bus/usb-serial/devices/ttyUSB7/latency_timer") << text;
  }
  [[nodiscard]] std::string latency_text() const {
    std::ifstream in(root / "sys/bus/usb-serial/devices/ttyUSB7/latency_timer");
    return {std::istreambuf_iterator<char>(in), {}};
  }
  [[nodiscard]] std::string sys() const { return (root / "sys").string(); }
  [[nodiscard]] std::string dev(const std::string& name) const { return (root / "dev" / name).string(); }
  fs::path root;
};

}  // namespace

TEST_CASE_METHOD(FakeSysfs, "the FTDI latency timer is read through the tty's symlink") {
  auto direct = ftdi_latency_timer_ms(dev("ttyUSB7"), sys());
  REQUIRE(direct.ok());
  CHECK(*direct == 16);
  auto via_link = ftdi_latency_timer_ms(dev("swarmloc/dxl"), sys());
  REQUIRE(via_link.ok());
  CHECK(*via_link == 16);
}

TEST_CASE_METHOD(FakeSysfs, "setting the FTDI latency timer writes the sysfs attribute") {
  REQUIRE(set_ftdi_latency_timer_ms(dev("swarmloc/dxl"), 1, sys()).ok());
  CHECK(latency_text() == "1\n");
  CHECK(ftdi_latency_timer_ms(dev("ttyUSB7"), sys()).value_or(-1) == 1);
  auto bad = set_ftdi_latency_timer_ms(dev("ttyUSB7"), 0, sys());
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().kind == ErrorKind::invalid_argument);
  CHECK(latency_text() == "1\n");  // untouched by the refused value
}

TEST_CASE_METHOD(FakeSysfs, "a port without a latency timer is not an FTDI port") {
  auto acm = ftdi_latency_timer_ms(dev("ttyACM0"), sys());
  REQUIRE_FALSE(acm.ok());
  CHECK(acm.error().kind == ErrorKind::unsupported);
  CHECK_THAT(acm.error().message, Catch::Contains("ttyACM0") && Catch::Contains("FTDI"));
  auto set = set_ftdi_latency_timer_ms(dev("ttyACM0"), 1, sys());
  REQUIRE_FALSE(set.ok());
  CHECK(set.error().kind == ErrorKind::unsupported);
}

TEST_CASE_METHOD(FakeSysfs, "a missing tty is not_found and garbage in sysfs is a protocol error") {
  auto missing = ftdi_latency_timer_ms(dev("ttyUSB9"), sys());
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().kind == ErrorKind::not_found);
  CHECK_THAT(missing.error().message, Catch::Contains("ttyUSB9"));
  for (const char* junk : {"", "abc\n", "300\n", "16 ms\n"}) {
    write_latency(junk);
    auto r = ftdi_latency_timer_ms(dev("ttyUSB7"), sys());
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().kind == ErrorKind::protocol);
    CHECK_THAT(r.error().message, Catch::Contains("latency_timer"));
  }
}
