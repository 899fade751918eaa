// See3CAM extension controls over HID (e-con Systems, VID 0x2560). Protocol from e-con's
// open-source qtcam (src/uvccamera.cpp, src/see3cam_130.cpp): 64-byte output reports (65 with
// the report id), one 64-byte input report in reply whose first byte echoes the command.
// Verified only against qtcam's source, not a device: see docs/bringup-camera.md.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>

#include "swarmloc/hal/usb.hpp"

namespace swarmloc::camera {

inline constexpr std::uint16_t kEconVendorId = 0x2560;
inline constexpr std::uint8_t kReadFirmwareVersion = 0x40;  // qtcam READFIRMWAREVERSION
inline constexpr std::uint8_t kGetUniqueId = 0x41;          // qtcam GET_UNIQUE_ID
inline constexpr std::uint8_t kCameraControl130 = 0x7B;     // CAMERA_CONTROL_130
inline constexpr std::size_t kReportBytes = 64;

struct See3CamFirmware {
  std::uint8_t major = 0;
  std::uint8_t minor = 0;
  std::uint16_t sdk = 0;
  std::uint16_t svn = 0;
  [[nodiscard]] std::string to_string() const;  // "major.minor.sdk.svn", as qtcam shows it
};

// How long a reply is waited for: e-con's own application (qtcam, uvccamera.h TIMEOUT) waits
// 2 s for every HID reply; the firmware answers within milliseconds when idle, but may take
// longer while it reconfigures the sensor (a stream starting), and a shorter wait would then
// report a camera that answers as one that does not.
inline constexpr hal::Duration kSee3CamReplyTimeout = std::chrono::milliseconds(2000);

class See3Cam {
 public:
  explicit See3Cam(hal::HidDevice& hid, hal::Duration timeout = kSee3CamReplyTimeout)
      : hid_(hid), timeout_(timeout) {}
  hal::Result<See3CamFirmware> firmware_version();
  hal::Result<std::uint32_t> unique_id();
  // One command/reply exchange: sends [cmd bytes...] and waits (really: until `timeout`) for the
  // reply whose byte 0 is request[0]; other reports (stale replies) are skipped.
  hal::Result<std::array<std::uint8_t, kReportBytes>> exchange(
      std::span<const std::uint8_t> request);

 private:
  hal::HidDevice& hid_;
  hal::Duration timeout_;
};

}  // namespace swarmloc::camera
