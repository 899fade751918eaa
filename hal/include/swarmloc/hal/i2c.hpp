// I2C: one core primitive (transfer) per bus, register helpers on top, and a device handle
// that binds address, framing and timeout once (ArduPilot's AP_HAL::I2CDevice).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <utility>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::hal {

// How a write-then-read transfer is framed on the wire.
enum class I2cFraming : std::uint8_t {
  repeated_start,  // S addr+W data Sr addr+R data P (one I2C_RDWR with two messages)
  stop_between,    // S addr+W data P, then S addr+R data P (two separate transactions);
                   // the LIDAR-Lite v3 needs this: it does not support repeated START.
};

class I2cBus {
 public:
  virtual ~I2cBus() = default;
  // Writes `write` (may be empty) then reads exactly read.size() bytes (may be empty) from
  // the 7-bit address. A failure never leaves partial data in `read` that looks valid: the
  // caller must treat `read` as garbage unless the result is ok. No default framing: a
  // device that forbids repeated START (LIDAR-Lite v3) must never get one by omission.
  virtual Status transfer(std::uint8_t addr7, std::span<const std::uint8_t> write,
                          std::span<std::uint8_t> read, Duration timeout, I2cFraming framing) = 0;
  // "i2c-dev /dev/i2c-1", "mock", "mcp2221 SN 0001234": for messages and logs.
  [[nodiscard]] virtual std::string describe() const = 0;
};

// One burst: [reg, value] then STOP.
Status write_register(I2cBus& bus, std::uint8_t addr7, std::uint8_t reg, std::uint8_t value,
                      Duration timeout);
// Pointer write of `reg`, then a read of out.size() bytes, framed as asked.
Status read_registers(I2cBus& bus, std::uint8_t addr7, std::uint8_t reg,
                      std::span<std::uint8_t> out, Duration timeout, I2cFraming framing);
Result<std::uint8_t> read_register(I2cBus& bus, std::uint8_t addr7, std::uint8_t reg,
                                   Duration timeout, I2cFraming framing);

// One target on a bus: the address, the framing the device needs and the timeout are set
// once, so a driver cannot get them wrong at one call site. Errors name the device
// ("LIDAR-Lite at 0x62: reading register 0x01: ...").
class I2cDevice {
 public:
  I2cDevice(I2cBus& bus, std::uint8_t addr7, I2cFraming framing, Duration timeout,
            std::string name = "I2C device")
      : bus_(&bus), addr7_(addr7), framing_(framing), timeout_(timeout), name_(std::move(name)) {}

  Status transfer(std::span<const std::uint8_t> write, std::span<std::uint8_t> read);
  // `reg` is the pointer byte as sent (a device's auto-increment flag included).
  Status read_registers(std::uint8_t reg, std::span<std::uint8_t> out);
  Result<std::uint8_t> read_register(std::uint8_t reg);
  Status write_register(std::uint8_t reg, std::uint8_t value);

  // Extra attempts for a failed register read. Only reads are retried: they are idempotent,
  // a repeated write (an acquisition command) is not. An invalid argument is never retried.
  void set_read_retries(unsigned retries) { read_retries_ = retries; }
  // A device that moved to another address (LIDAR-Lite serial-number procedure).
  void set_address(std::uint8_t addr7) { addr7_ = addr7; }
  void set_timeout(Duration timeout) { timeout_ = timeout; }

  [[nodiscard]] std::uint8_t address() const { return addr7_; }
  [[nodiscard]] I2cFraming framing() const { return framing_; }
  [[nodiscard]] Duration timeout() const { return timeout_; }
  [[nodiscard]] unsigned read_retries() const { return read_retries_; }
  [[nodiscard]] I2cBus& bus() const { return *bus_; }

 private:
  [[nodiscard]] Error in_context(Error e, const std::string& what) const;

  I2cBus* bus_;
  std::uint8_t addr7_;
  I2cFraming framing_;
  Duration timeout_;
  std::string name_;
  unsigned read_retries_ = 0;
};

}  // namespace swarmloc::hal
