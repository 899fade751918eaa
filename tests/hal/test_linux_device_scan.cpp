// The /dev + sysfs inventory against a fake tree laid out like the kernel's.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "swarmloc/hal/linux/device_scan.hpp"

using namespace swarmloc::hal::sys;
namespace fs = std::filesystem;

namespace {

struct FakeTree {
  FakeTree() {
    base = fs::temp_directory_path() / ("swarmloc_scan_" + std::to_string(::getpid()));
    fs::remove_all(base);
    roots.dev = (base / "dev").string();
    roots.sysfs = (base / "sys").string();
    fs::create_directories(base / "dev");
  }
  ~FakeTree() { fs::remove_all(base); }
  void file(const fs::path& rel, const std::string& text) const {
    fs::create_directories((base / rel).parent_path());
    std::ofstream(base / rel) << text;
  }
  void link(const fs::path& rel, const fs::path& target) const {
    fs::create_directories((base / rel).parent_path());
    fs::create_symlink(target, base / rel);
  }
  // A USB device 1-<port> with one interface, like drivers/usb/core does it.
  fs::path usb_device(const std::string& port, const std::string& vid,
                      const std::string& pid) const {
    const fs::path dev = fs::path("sys/devices/pci0000:00/usb1") / ("1-" + port);
    file(dev / "idVendor", vid + "\n");
    file(dev / "idProduct", pid + "\n");
    return dev / ("1-" + port + ":1.0");
  }
  fs::path base;
  ScanRoots roots;
};

}  // namespace

TEST_CASE_METHOD(FakeTree, "an empty machine lists nothing and does not fail") {
  CHECK(scan_i2c_adapters(roots).empty());
  CHECK(scan_gpio_chips(roots).empty());
  CHECK(scan_video_nodes(roots).empty());
  CHECK(scan_serial_ports(roots).empty());
  CHECK(scan_swarmloc_links(roots).empty());
  ScanRoots nowhere{"/nonexistent-swarmloc-dev", "/nonexistent-swarmloc-sys"};
  CHECK(scan_serial_ports(nowhere).empty());
}

TEST_CASE_METHOD(FakeTree, "I2C adapters are listed in bus order with their sysfs names") {
  file("dev/i2c-10", "");
  file("dev/i2c-2", "");
  file("dev/i2c-notabus", "");
  file("sys/class/i2c-dev/i2c-2/name", "MCP2221 usb-i2c bridge\n");
  const auto list = scan_i2c_adapters(roots);
  REQUIRE(list.size() == 2);
  CHECK(list[0].path == roots.dev + "/i2c-2");
  CHECK(list[0].name == "MCP2221 usb-i2c bridge");
  CHECK(list[1].path == roots.dev + "/i2c-10");
  CHECK(list[1].name.empty());
}

TEST_CASE_METHOD(FakeTree,
                 "a U2D2 serial port shows its driver, role and a 16 ms latency warning") {
  const fs::path intf = usb_device("3", "0403", "6014");
  file(intf / "ttyUSB0/uevent", "");
  file("sys/bus/usb-serial/drivers/ftdi_sio/uevent", "");
  link(intf / "ttyUSB0/driver", base / "sys/bus/usb-serial/drivers/ftdi_sio");
  link("sys/class/tty/ttyUSB0/device", base / intf / "ttyUSB0");
  file("sys/bus/usb-serial/devices/ttyUSB0/latency_timer", "16\n");
  file("dev/ttyUSB0", "");

  auto list = scan_serial_ports(roots);
  REQUIRE(list.size() == 1);
  CHECK(list[0].driver == "ftdi_sio");
  REQUIRE(list[0].usb.has_value());
  CHECK(list[0].usb->vendor_id == 0x0403);
  CHECK(list[0].usb->product_id == 0x6014);
  CHECK_THAT(list[0].role, Catch::Contains("U2D2"));
  REQUIRE(list[0].latency_ms.has_value());
  CHECK(*list[0].latency_ms == 16);
  CHECK_THAT(list[0].warning, Catch::Contains("16 ms") && Catch::Contains("latency_timer"));

  file("sys/bus/usb-serial/devices/ttyUSB0/latency_timer", "1\n");
  list = scan_serial_ports(roots);
  REQUIRE(list.size() == 1);
  CHECK(list[0].latency_ms == 1);
  CHECK(list[0].warning.empty());
}

TEST_CASE_METHOD(FakeTree, "a ttyACM port has no latency timer and no warning") {
  const fs::path intf = usb_device("4", "2341", "0043");
  file("sys/bus/usb/drivers/cdc_acm/uevent", "");
  link(intf / "driver", base / "sys/bus/usb/drivers/cdc_acm");
  link("sys/class/tty/ttyACM0/device", base / intf);
  file("dev/ttyACM0", "");
  file("dev/ttyS0", "");  // not a USB port: not listed
  const auto list = scan_serial_ports(roots);
  REQUIRE(list.size() == 1);
  CHECK(list[0].driver == "cdc_acm");
  CHECK(list[0].usb->vendor_id == 0x2341);
  CHECK(list[0].role.empty());
  CHECK_FALSE(list[0].latency_ms.has_value());
  CHECK(list[0].warning.empty());
}

TEST_CASE_METHOD(FakeTree, "video nodes carry their sysfs name, index and the camera's USB ids") {
  const fs::path intf = usb_device("2", "2560", "c0d0");
  fs::create_directories(base / intf);
  link("sys/class/video4linux/video0/device", base / intf);
  file("sys/class/video4linux/video0/name", "See3CAM_130\n");
  file("sys/class/video4linux/video0/index", "0\n");
  file("dev/video0", "");
  file("dev/video1", "");  // metadata node without sysfs info: still listed
  const auto list = scan_video_nodes(roots);
  REQUIRE(list.size() == 2);
  CHECK(list[0].name == "See3CAM_130");
  CHECK(list[0].index == 0);
  REQUIRE(list[0].usb.has_value());
  CHECK(list[0].usb->vendor_id == 0x2560);
  CHECK_THAT(list[0].role, Catch::Contains("See3CAM_130"));
  CHECK(list[1].path == roots.dev + "/video1");
  CHECK_FALSE(list[1].usb.has_value());
}

TEST_CASE_METHOD(FakeTree, "gpiochips and /dev/swarmloc links are listed, dangling links flagged") {
  file("dev/gpiochip0", "");  // not a real chip: label unknown
  file("dev/ttyUSB0", "");
  link("dev/swarmloc/dxl", base / "dev/ttyUSB0");
  link("dev/swarmloc/camera", base / "dev/video7");
  const auto chips = scan_gpio_chips(roots);
  REQUIRE(chips.size() == 1);
  CHECK(chips[0].lines == -1);
  const auto links = scan_swarmloc_links(roots);
  REQUIRE(links.size() == 2);
  CHECK(links[0].path == roots.dev + "/swarmloc/camera");
  CHECK(links[0].target.empty());
  CHECK(links[1].path == roots.dev + "/swarmloc/dxl");
  CHECK(links[1].target == fs::canonical(base / "dev/ttyUSB0").string());
}
