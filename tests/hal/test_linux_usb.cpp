// libusb / hidapi backends: the helpers under them, and enumeration on whatever this machine has.
#include <catch2/catch.hpp>
#include <chrono>
#include <climits>
#include <vector>

#include "swarmloc/hal/linux/usb_enum.hpp"

using namespace swarmloc::hal;
using namespace swarmloc::hal::sys;
using namespace std::chrono_literals;

TEST_CASE("USB sysfs names follow the kernel's bus-port.port scheme") {
  const std::vector<std::uint8_t> none;
  CHECK(usb_sysfs_name(2, none) == "usb2");
  const std::vector<std::uint8_t> one{3};
  CHECK(usb_sysfs_name(1, one) == "1-3");
  const std::vector<std::uint8_t> deep{1, 4, 2};
  CHECK(usb_sysfs_name(1, deep) == "1-1.4.2");
}

TEST_CASE("hidapi wide strings become UTF-8, bad code points U+FFFD") {
  CHECK(utf8_from_wide(nullptr).empty());
  CHECK(utf8_from_wide(L"MCP2221 USB-I2C/UART Combo") == "MCP2221 USB-I2C/UART Combo");
  CHECK(utf8_from_wide(L"See3CAM_130 \u00e9\u20ac") == "See3CAM_130 \xc3\xa9\xe2\x82\xac");
  const wchar_t astral[] = {static_cast<wchar_t>(0x1F4F7), 0};
  CHECK(utf8_from_wide(astral) == "\xf0\x9f\x93\xb7");
  const wchar_t bad[] = {static_cast<wchar_t>(0xD800), static_cast<wchar_t>(0x110000), 0};
  CHECK(utf8_from_wide(bad) == "\xef\xbf\xbd\xef\xbf\xbd");
}

TEST_CASE("HID output reports are sent with report id 0 in front") {
  const std::vector<std::uint8_t> report{0x10, 0x00, 0x20};
  CHECK(hid_output_buffer(report) == std::vector<std::uint8_t>{0x00, 0x10, 0x00, 0x20});
  std::vector<std::uint8_t> mcp(64, 0xAB);  // one MCP2221A command report
  const auto buf = hid_output_buffer(mcp);
  CHECK(buf.size() == 65);
  CHECK(buf[0] == 0x00);
  CHECK(buf[64] == 0xAB);
}

TEST_CASE("HID read timeouts round up to milliseconds and never mean forever") {
  CHECK(hid_timeout_ms(0ms) == 0);
  CHECK(hid_timeout_ms(-5ms) == 0);  // a past deadline polls, never blocks (-1)
  CHECK(hid_timeout_ms(1us) == 1);
  CHECK(hid_timeout_ms(1ms) == 1);
  CHECK(hid_timeout_ms(1500us) == 2);
  CHECK(hid_timeout_ms(std::chrono::hours{24 * 365 * 100}) == INT_MAX);
}

TEST_CASE(
    "hidapi failures are told apart by hid_error's text: a signal is retried, an unplug is "
    "disconnected") {
  CHECK(classify_hid_error("Interrupted system call") == HidFailure::interrupted);
  CHECK(classify_hid_error("hid_read_timeout: unexpected poll error (device disconnected)") ==
        HidFailure::disconnected);
  CHECK(classify_hid_error("No such device") == HidFailure::disconnected);
  CHECK(classify_hid_error("Input/output error") ==
        HidFailure::disconnected);  // hidraw read after unplug
  CHECK(classify_hid_error("Broken pipe") == HidFailure::disconnected);
  CHECK(classify_hid_error("Permission denied") == HidFailure::other);
  CHECK(classify_hid_error("") == HidFailure::other);
}

TEST_CASE("libusb enumeration lists this machine's devices with known roles filled in") {
  auto e = make_libusb_enumerator();
  if (!e) {
    // A container without usbfs: the failure must say what failed.
    CHECK(e.error().kind == ErrorKind::io);
    CHECK_THAT(e.error().message, Catch::Contains("libusb"));
    return;
  }
  auto list = (*e)->list();
  REQUIRE(list.ok());
  for (const auto& d : *list) {
    CHECK(d.role == known_usb_name(d.vendor_id, d.product_id));
    CHECK(d.bus > 0);
  }
}

TEST_CASE("hidapi enumeration works with nothing attached, and a bogus path fails clearly") {
  auto e = make_hidapi_enumerator();
  REQUIRE(e.ok());
  auto all = (*e)->list(0, 0);
  REQUIRE(all.ok());
  auto mcp = (*e)->list(0x04d8, 0x00dd);
  REQUIRE(mcp.ok());
  for (const auto& d : *mcp) {
    CHECK(d.vendor_id == 0x04d8);
    CHECK(d.product_id == 0x00dd);
  }
  HidDeviceInfo bogus;
  bogus.path = "/dev/hidraw-swarmloc-none";
  auto dev = (*e)->open(bogus);
  REQUIRE_FALSE(dev.ok());
  CHECK_THAT(dev.error().message, Catch::Contains("/dev/hidraw-swarmloc-none"));
  CHECK((*e)->open(HidDeviceInfo{}).error().kind == ErrorKind::invalid_argument);
}
