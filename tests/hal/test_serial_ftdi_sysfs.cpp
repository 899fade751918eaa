// The FTDI latency-timer sysfs path and the divisor-rounded baud rate, against a fake sysfs tree.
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
    // As in sysfs: the usb-serial entry links to the port under its USB interface and device.
    usb_device = root / "sys/devices/pci0000:00/usb1/1-2";
    fs::create_directories(usb_device / "1-2:1.0/ttyUSB7");
    fs::create_directories(root / "sys/bus/usb-serial/devices");
    fs::create_symlink(usb_device / "1-2:1.0/ttyUSB7", root / "sys/bus/usb-serial/devices/ttyUSB7");
    set_descriptor("0900", " 1");  // a U2D2: FT232H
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
  void set_descriptor(const std::string& bcd_device, const std::string& interfaces) const {
    std::ofstream(usb_device / "bcdDevice") << bcd_device << "\n";
    std::ofstream(usb_device / "bNumInterfaces") << interfaces << "\n";
  }
  [[nodiscard]] std::string latency_text() const {
    std::ifstream in(root / "sys/bus/usb-serial/devices/ttyUSB7/latency_timer");
    return {std::istreambuf_iterator<char>(in), {}};
  }
  [[nodiscard]] std::string sys() const { return (root / "sys").string(); }
  [[nodiscard]] std::string dev(const std::string& name) const {
    return (root / "dev" / name).string();
  }
  fs::path root;
  fs::path usb_device;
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

TEST_CASE("FTDI chips are told apart as ftdi_sio does, by bcdDevice and interface count") {
  CHECK(ftdi_chip_from_descriptor(0x0900, 1)->name == "FT232H");
  CHECK(ftdi_chip_from_descriptor(0x0900, 1)->clock == FtdiBaudClock::hi_speed_12mhz);
  CHECK(ftdi_chip_from_descriptor(0x0600, 1)->name == "FT232R");
  CHECK(ftdi_chip_from_descriptor(0x0600, 1)->clock == FtdiBaudClock::bm_3mhz);
  CHECK(ftdi_chip_from_descriptor(0x1000, 1)->name == "FT-X");
  CHECK(ftdi_chip_from_descriptor(0x0700, 2)->name == "FT2232H");
  CHECK(ftdi_chip_from_descriptor(0x0500, 2)->name == "FT2232C");
  CHECK_FALSE(ftdi_chip_from_descriptor(0x0200, 1).has_value());  // FT232AM: other rules
}

TEST_CASE("the wire rate follows the FTDI divisor, which the termios read-back cannot show") {
  // FT232H: 12 MHz / (n + k/8) from 1200 baud.
  CHECK(ftdi_wire_baud(FtdiBaudClock::hi_speed_12mhz, 1'000'000) == 1'000'000);
  CHECK(ftdi_wire_baud(FtdiBaudClock::hi_speed_12mhz, 4'500'000) == 4'571'429);  // 96/21 MHz
  CHECK(ftdi_wire_baud(FtdiBaudClock::hi_speed_12mhz, 57'600) == 57'588);        // divisor 208.375
  CHECK(ftdi_wire_baud(FtdiBaudClock::hi_speed_12mhz, 300) == 300);  // 3 MHz path below 1200
  // FT232R: 3 MHz / (n + k/8), at most 3 Mbaud; above that ftdi_sio falls back to 9600.
  CHECK(ftdi_wire_baud(FtdiBaudClock::bm_3mhz, 3'000'000) == 3'000'000);
  CHECK(ftdi_wire_baud(FtdiBaudClock::bm_3mhz, 2'000'000) == 2'000'000);  // divisor 1.5
  CHECK(ftdi_wire_baud(FtdiBaudClock::bm_3mhz, 2'500'000) == 2'400'000);  // 1.25: 4 % slow
  CHECK(ftdi_wire_baud(FtdiBaudClock::bm_3mhz, 4'500'000) == 9'600);
}

TEST_CASE_METHOD(FakeSysfs, "an FTDI port reports the rate its chip's divisor really gives") {
  auto u2d2 = ftdi_baud(dev("swarmloc/dxl"), 4'500'000, sys());
  REQUIRE(u2d2.ok());
  CHECK(u2d2->chip.name == "FT232H");
  CHECK(u2d2->wire == 4'571'429);
  CHECK_FALSE(u2d2->off());  // +1.6 %
  CHECK_THAT(u2d2->describe(),
             Catch::Contains("FT232H") && Catch::Contains("4571429") && Catch::Contains("+1.6"));

  set_descriptor("0600", " 1");  // an FT232R adapter
  auto slow = ftdi_baud(dev("ttyUSB7"), 2'500'000, sys());
  REQUIRE(slow.ok());
  CHECK(slow->wire == 2'400'000);
  CHECK(slow->off());
  CHECK_THAT(slow->describe(), Catch::Contains("-4.0"));
  auto fallback = ftdi_baud(dev("ttyUSB7"), 4'500'000, sys());
  REQUIRE(fallback.ok());
  CHECK(fallback->wire == 9'600);
  CHECK(fallback->off());
}

TEST_CASE_METHOD(FakeSysfs,
                 "a port that is not ftdi_sio, or an unknown chip, has no divisor rate") {
  auto acm = ftdi_baud(dev("ttyACM0"), 57'600, sys());
  REQUIRE_FALSE(acm.ok());
  CHECK(acm.error().kind == ErrorKind::unsupported);
  set_descriptor("0200", " 1");
  auto am = ftdi_baud(dev("ttyUSB7"), 57'600, sys());
  REQUIRE_FALSE(am.ok());
  CHECK(am.error().kind == ErrorKind::unsupported);
  CHECK_THAT(am.error().message, Catch::Contains("0200"));
}
