// libusb enumeration of USB devices and hidapi (hidraw) HID devices: how `swarmloc devices`
// finds the U2D2, the MCP2221A and the See3CAM, and how the MCP2221A backend talks to it.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/result.hpp"
#include "swarmloc/hal/usb.hpp"

namespace swarmloc::hal::sys {

// Fills UsbDeviceInfo::role from known_usb_name. Strings come from the string descriptors
// when the device can be opened (usbfs write access), else from sysfs (world-readable),
// else stay empty. Errors: io when libusb cannot initialise (no usbfs, e.g. in a container).
Result<std::unique_ptr<UsbEnumerator>> make_libusb_enumerator();

// hidapi over hidraw. open(): hid_open_path; write() prefixes report id 0; read() uses
// hid_read_timeout; errors carry hid_error's text.
Result<std::unique_ptr<HidEnumerator>> make_hidapi_enumerator();

// ---- Helpers under the backends, exposed for tests ----
// The sysfs name of a USB device: "usb2" for a root hub, "1-1.4.2" for bus 1, ports 1,4,2.
std::string usb_sysfs_name(std::uint8_t bus, std::span<const std::uint8_t> port_path);
// hidapi's wchar_t strings (UTF-32 on Linux) as UTF-8; invalid code points become U+FFFD.
std::string utf8_from_wide(const wchar_t* text);
// The buffer hid_write takes: report id 0 (MCP2221A has no numbered reports), then the report.
std::vector<std::uint8_t> hid_output_buffer(std::span<const std::uint8_t> report);
// A Duration as hid_read_timeout's milliseconds, rounded up (never 0 for a positive wait,
// never -1 = "forever" for a past deadline).
int hid_timeout_ms(Duration timeout) noexcept;
// What a hidapi failure was, from hid_error()'s text: hidapi's hidraw backend keeps the
// reason only as text (strerror or its own message) and errno may be changed by its cleanup
// before it returns, so errno is not a reliable classifier.
enum class HidFailure : std::uint8_t { interrupted, disconnected, other };
HidFailure classify_hid_error(std::string_view text) noexcept;

}  // namespace swarmloc::hal::sys
