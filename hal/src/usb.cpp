#include "swarmloc/hal/usb.hpp"

#include <array>

namespace swarmloc::hal {

namespace {
// See3CAM PIDs from e-con's qtcam (src/uvccamera.cpp, initCameraEnumMap).
constexpr std::array<KnownUsbDevice, 7> kKnown{{
    {0x0403, 0x6014, "U2D2 Dynamixel adapter (FTDI FT232H)"},
    {0x04d8, 0x00dd, "MCP2221A USB-I2C bridge"},
    {0x10c4, 0xea90, "CP2112 USB-I2C bridge"},
    {0x2560, 0xc0d0, "See3CAM_130 camera"},
    {0x2560, 0xc0d3, "See3CAM_130A camera"},
    {0x2560, 0xc0d6, "See3CAM_130D camera"},
    {0x2560, 0xc0da, "See3CAM_130E camera"},
}};
}  // namespace

std::span<const KnownUsbDevice> known_usb_devices() noexcept {
  return kKnown;
}

std::string_view known_usb_name(std::uint16_t vid, std::uint16_t pid) noexcept {
  for (const auto& d : kKnown)
    if (d.vendor_id == vid && d.product_id == pid) return d.name;
  return {};
}

}  // namespace swarmloc::hal
