// What /dev and sysfs say about the device nodes swarmloc uses (for `swarmloc devices`):
// I2C adapters, GPIO chips, video nodes, USB serial ports with their FTDI latency timer, and
// the /dev/swarmloc/* symlinks made by the udev rules. Only paths and sysfs attributes are
// read here; nothing is opened for I/O (the V4L2 query belongs to the camera code).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace swarmloc::hal::sys {

// Where to look; tests point both at a fake tree.
struct ScanRoots {
  std::string dev = "/dev";
  std::string sysfs = "/sys";
};

struct UsbIds {
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
};

struct I2cAdapterEntry {
  std::string path;  // /dev/i2c-1
  std::string name;  // adapter name from /sys/class/i2c-dev/i2c-1/name ("MCP2221 usb-i2c bridge")
};

struct GpioChipEntry {
  std::string path;   // /dev/gpiochip0
  std::string label;  // from libgpiod when the chip can be opened, else empty
  int lines = -1;     // -1 when unknown
};

struct VideoNodeEntry {
  std::string path;           // /dev/video0
  std::string name;           // /sys/class/video4linux/video0/name
  int index = -1;             // .../index: 0 is the capture node of a UVC camera
  std::optional<UsbIds> usb;  // of the USB device above it, when there is one
  std::string role;           // known_usb_name, empty if unknown
};

struct SerialPortEntry {
  std::string path;    // /dev/ttyUSB0
  std::string driver;  // ftdi_sio, cdc_acm, ...
  std::optional<UsbIds> usb;
  std::string role;
  std::optional<int> latency_ms;  // ftdi_sio only
  std::string warning;            // non-empty when the port will be slow (latency 16 ms)
};

struct SymlinkEntry {
  std::string path;    // /dev/swarmloc/dxl
  std::string target;  // /dev/ttyUSB0 (resolved), or empty when dangling
};

std::vector<I2cAdapterEntry> scan_i2c_adapters(const ScanRoots& roots = {});
std::vector<GpioChipEntry> scan_gpio_chips(const ScanRoots& roots = {});
std::vector<VideoNodeEntry> scan_video_nodes(const ScanRoots& roots = {});
std::vector<SerialPortEntry> scan_serial_ports(const ScanRoots& roots = {});
std::vector<SymlinkEntry> scan_swarmloc_links(const ScanRoots& roots = {});

// The kernel default FTDI latency timer (drivers/usb/serial/ftdi_sio.c: priv->latency = 16):
// each Dynamixel reply then waits up to 16 ms in the adapter. The udev rule sets 1 ms.
inline constexpr int kFtdiDefaultLatencyMs = 16;

}  // namespace swarmloc::hal::sys
