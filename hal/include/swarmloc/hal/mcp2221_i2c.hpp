// The Microchip MCP2221A USB-to-I2C bridge driven through its HID command set (datasheet
// DS20005565 §3): for machines without the hid-mcp2221 kernel driver, so a LIDAR-Lite can
// be brought up from any laptop. Every command is one 64-byte output report answered by one
// 64-byte input report that echoes the command code.
//
// A write-then-read with I2cFraming::stop_between is sent as 0x90 (write, STOP) then 0x91
// (read, STOP); repeated_start uses 0x94 (write, no STOP) then 0x93 (read, repeated START).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/i2c.hpp"
#include "swarmloc/hal/usb.hpp"

namespace swarmloc::hal {

inline constexpr std::uint16_t kMcp2221Vid = 0x04d8;
inline constexpr std::uint16_t kMcp2221Pid = 0x00dd;
inline constexpr std::size_t kMcp2221ReportSize = 64;

namespace mcp2221 {
// Command codes (first byte of every report).
inline constexpr std::uint8_t kStatusSetParameters = 0x10;
inline constexpr std::uint8_t kI2cWriteData = 0x90;  // START ... STOP
inline constexpr std::uint8_t kI2cWriteDataRepeatedStart = 0x92;
inline constexpr std::uint8_t kI2cWriteDataNoStop = 0x94;
inline constexpr std::uint8_t kI2cReadData = 0x91;  // START ... STOP
inline constexpr std::uint8_t kI2cReadDataRepeatedStart = 0x93;
inline constexpr std::uint8_t kI2cGetData = 0x40;
// Status/Set Parameters fields.
inline constexpr std::uint8_t kCancelTransfer = 0x10;     // byte 2
inline constexpr std::uint8_t kSetSpeed = 0x20;           // byte 3, divider in byte 4
inline constexpr std::uint8_t kSpeedAccepted = 0x20;      // response byte 3
inline constexpr std::uint8_t kStatusAddressNack = 0x40;  // response byte 20 mask
// I2C engine states seen in Get I2C Data responses (byte 2).
inline constexpr std::uint8_t kEngineReadComplete = 0x55;
inline constexpr std::uint8_t kEngineReadPartial = 0x54;
inline constexpr std::uint8_t kEngineAddressNack = 0x25;
// The engine's own time-outs (datasheet, the I2C state byte; Linux hid-mcp2221 maps them to
// ETIMEDOUT): START, address, data and STOP not completed on the bus (SCL held low, a target
// stretching the clock for ever).
inline constexpr std::uint8_t kEngineStartTimeout = 0x12;
inline constexpr std::uint8_t kEngineAddressTimeout = 0x23;
inline constexpr std::uint8_t kEngineDataTimeout = 0x44;
inline constexpr std::uint8_t kEngineStopTimeout = 0x62;
inline constexpr std::size_t kMaxChunk = 60;  // data bytes per report
inline constexpr std::uint32_t kClockHz = 12'000'000;
}  // namespace mcp2221

struct Mcp2221Status {
  std::uint8_t cancel_result = 0;  // byte 2: 0x10 marked for cancellation, 0x11 already idle
  std::uint8_t speed_result = 0;   // byte 3: 0x20 accepted, 0x21 not set
  std::uint8_t i2c_state = 0;      // byte 8: 0 = idle
  std::uint16_t requested_length = 0;
  std::uint16_t transferred_length = 0;
  std::uint8_t divider = 0;   // byte 14
  std::uint16_t address = 0;  // bytes 16..17
  bool scl_high = false;      // byte 22
  bool sda_high = false;      // byte 23
  bool address_nack = false;  // byte 20 & 0x40
};

class Mcp2221I2c final : public I2cBus {
 public:
  Mcp2221I2c(std::unique_ptr<HidDevice> device, Clock& clock, std::string label = {});

  Status transfer(std::uint8_t addr7, std::span<const std::uint8_t> write,
                  std::span<std::uint8_t> read, Duration timeout, I2cFraming framing) override;
  [[nodiscard]] std::string describe() const override;

  Result<Mcp2221Status> status();
  // Cancels a transfer in progress and frees the bus (the chip needs a few hundred µs).
  Status cancel();
  Status set_speed_hz(std::uint32_t hz);
  // divider = 12 MHz / f_SCL − 3 (datasheet; the kernel driver computes the same).
  static Result<std::uint8_t> speed_divider(std::uint32_t hz);

  // Building blocks, public for tests: the report for one command.
  static std::array<std::uint8_t, kMcp2221ReportSize> write_report(
      std::uint8_t command, std::uint8_t addr7, std::uint16_t total_length,
      std::span<const std::uint8_t> chunk);
  static std::array<std::uint8_t, kMcp2221ReportSize> read_report(std::uint8_t command,
                                                                  std::uint8_t addr7,
                                                                  std::uint16_t length);

 private:
  using Report = std::array<std::uint8_t, kMcp2221ReportSize>;
  Result<Report> command(const Report& out, TimePoint deadline);
  Status write_phase(std::uint8_t cmd, std::uint8_t addr7, std::span<const std::uint8_t> data,
                     TimePoint deadline);
  Status read_phase(std::uint8_t cmd, std::uint8_t addr7, std::span<std::uint8_t> out,
                    TimePoint deadline);
  Status wait_write_done(std::uint8_t addr7, TimePoint deadline);
  // The error for an engine failure state (NACK, or one of the engine's time-outs), after
  // cancelling the transfer so the bus is free for the next one.
  Status engine_error(std::uint8_t state, std::uint8_t addr7, const char* what);
  void cancel_quietly();

  std::unique_ptr<HidDevice> device_;
  Clock& clock_;
  std::string label_;
};

// Opens the MCP2221 with `serial` (empty = the only one). When none is visible through HID
// but the kernel driver has one, the error explains how to use or unbind it.
Result<std::unique_ptr<Mcp2221I2c>> open_mcp2221(HidEnumerator& hid, Clock& clock,
                                                 std::string_view serial = {},
                                                 const std::filesystem::path& sysfs_root = "/sys");

// MCP2221s bound to the kernel's hid-mcp2221 driver (which creates /dev/i2c-N and hides the
// hidraw node), read from sysfs.
struct Mcp2221KernelBinding {
  std::string hid_id;                    // "0003:04D8:00DD.0004"
  std::vector<std::string> i2c_devices;  // "/dev/i2c-7" for adapters named "MCP2221 usb-i2c bridge"
};
std::vector<Mcp2221KernelBinding> find_mcp2221_kernel_bindings(
    const std::filesystem::path& sysfs_root = "/sys");
// A paragraph telling a person what to do (use --bus /dev/i2c-N, or unbind/blacklist).
std::string explain_mcp2221_kernel_bindings(const std::vector<Mcp2221KernelBinding>& bindings);

}  // namespace swarmloc::hal
