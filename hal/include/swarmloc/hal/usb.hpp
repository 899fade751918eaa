// USB and HID discovery and HID report I/O (MCP2221A bridge, See3CAM extension controls).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::hal {

struct UsbDeviceInfo {
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
  std::uint8_t bus = 0;
  std::uint8_t address = 0;
  std::string manufacturer;
  std::string product;
  std::string serial;
  std::string role;  // what swarmloc knows it as ("U2D2 Dynamixel adapter"), empty if unknown
};

// The USB devices swarmloc knows by VID:PID (device ids are data).
struct KnownUsbDevice {
  std::uint16_t vendor_id;
  std::uint16_t product_id;
  std::string_view name;
};
std::span<const KnownUsbDevice> known_usb_devices() noexcept;
// The name of a known device, or empty.
std::string_view known_usb_name(std::uint16_t vid, std::uint16_t pid) noexcept;

class UsbEnumerator {
 public:
  virtual ~UsbEnumerator() = default;
  virtual Result<std::vector<UsbDeviceInfo>> list() = 0;
};

struct HidDeviceInfo {
  std::string path;
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
  std::string serial;
  std::string product;
  int interface_number = -1;
};

class HidDevice {
 public:
  virtual ~HidDevice() = default;
  // Sends one output report; `report` excludes the report-id byte (always 0 here).
  virtual Status write(std::span<const std::uint8_t> report) = 0;
  // Waits up to `timeout` for one input report; returns its length.
  virtual Result<std::size_t> read(std::span<std::uint8_t> report, Duration timeout) = 0;
  [[nodiscard]] virtual std::string describe() const = 0;
};

class HidEnumerator {
 public:
  virtual ~HidEnumerator() = default;
  // vid/pid 0 match anything.
  virtual Result<std::vector<HidDeviceInfo>> list(std::uint16_t vid, std::uint16_t pid) = 0;
  virtual Result<std::unique_ptr<HidDevice>> open(const HidDeviceInfo& info) = 0;
};

}  // namespace swarmloc::hal
