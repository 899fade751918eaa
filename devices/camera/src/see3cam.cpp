#include "swarmloc/camera/see3cam.hpp"

#include <array>
#include <cstdio>

namespace swarmloc::camera {

std::string See3CamFirmware::to_string() const {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%u.%u.%u.%u", unsigned{major}, unsigned{minor}, unsigned{sdk},
                unsigned{svn});
  return buf;
}

hal::Result<std::array<std::uint8_t, kReportBytes>> See3Cam::exchange(
    std::span<const std::uint8_t> request) {
  if (request.empty() || request.size() > kReportBytes)
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           "see3cam: request must be 1..64 bytes");
  std::array<std::uint8_t, kReportBytes> out{};
  std::copy(request.begin(), request.end(), out.begin());
  SWARMLOC_TRY(hid_.write(out));
  const auto deadline = hal::SystemClock::instance().now() + timeout_;
  for (;;) {
    const auto left = deadline - hal::SystemClock::instance().now();
    if (left <= hal::Duration::zero()) break;
    std::array<std::uint8_t, kReportBytes> in{};
    auto n = hid_.read(in, left);
    if (!n) {
      if (n.error().kind == hal::ErrorKind::timeout) break;
      return std::move(n).error();
    }
    if (*n >= 1 && in[0] == request[0]) return in;  // not a stale reply to something else
  }
  char buf[96];
  std::snprintf(buf, sizeof buf, "see3cam %s: no reply to command 0x%02x", hid_.describe().c_str(),
                unsigned{request[0]});
  return hal::make_error(hal::ErrorKind::timeout, buf);
}

hal::Result<See3CamFirmware> See3Cam::firmware_version() {
  const std::array<std::uint8_t, 1> req{kReadFirmwareVersion};
  SWARMLOC_TRY_ASSIGN(const auto in, exchange(req));
  // qtcam getFirmWareVersion: [1] major, [2] minor, [3..4] SDK, [5..6] SVN, big-endian
  return See3CamFirmware{in[1], in[2], static_cast<std::uint16_t>((in[3] << 8) | in[4]),
                         static_cast<std::uint16_t>((in[5] << 8) | in[6])};
}

hal::Result<std::uint32_t> See3Cam::unique_id() {
  const std::array<std::uint8_t, 1> req{kGetUniqueId};
  SWARMLOC_TRY_ASSIGN(const auto in, exchange(req));
  // qtcam getUniqueId: 32-bit id in [1..4], most significant byte first
  return (std::uint32_t{in[1]} << 24) | (std::uint32_t{in[2]} << 16) | (std::uint32_t{in[3]} << 8) |
         in[4];
}

}  // namespace swarmloc::camera
