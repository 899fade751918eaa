// I2C: one core primitive (transfer) per bus, register helpers on top.
#pragma once

#include <cstdint>
#include <span>
#include <string>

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
  // caller must treat `read` as garbage unless the result is ok.
  virtual Status transfer(std::uint8_t addr7, std::span<const std::uint8_t> write,
                          std::span<std::uint8_t> read, Duration timeout,
                          I2cFraming framing = I2cFraming::repeated_start) = 0;
  // "i2c-dev /dev/i2c-1", "mock", "mcp2221 SN 0001234": for messages and logs.
  [[nodiscard]] virtual std::string describe() const = 0;
};

// One burst: [reg, value] then STOP.
Status write_register(I2cBus& bus, std::uint8_t addr7, std::uint8_t reg, std::uint8_t value,
                      Duration timeout);
// Pointer write of `reg`, then a read of out.size() bytes, framed as asked.
Status read_registers(I2cBus& bus, std::uint8_t addr7, std::uint8_t reg,
                      std::span<std::uint8_t> out, Duration timeout,
                      I2cFraming framing = I2cFraming::repeated_start);
Result<std::uint8_t> read_register(I2cBus& bus, std::uint8_t addr7, std::uint8_t reg,
                                   Duration timeout,
                                   I2cFraming framing = I2cFraming::repeated_start);

}  // namespace swarmloc::hal
