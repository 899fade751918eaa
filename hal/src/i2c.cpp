#include "swarmloc/hal/i2c.hpp"

#include <array>

#include "swarmloc/hal/hex.hpp"

namespace swarmloc::hal {

Status write_register(I2cBus& bus, std::uint8_t addr7, std::uint8_t reg, std::uint8_t value,
                      Duration timeout) {
  // A write alone has no framing choice: it always ends with STOP.
  const std::array<std::uint8_t, 2> burst{reg, value};
  return bus.transfer(addr7, burst, {}, timeout, I2cFraming::stop_between);
}

Status read_registers(I2cBus& bus, std::uint8_t addr7, std::uint8_t reg,
                      std::span<std::uint8_t> out, Duration timeout, I2cFraming framing) {
  const std::array<std::uint8_t, 1> pointer{reg};
  return bus.transfer(addr7, pointer, out, timeout, framing);
}

Result<std::uint8_t> read_register(I2cBus& bus, std::uint8_t addr7, std::uint8_t reg,
                                   Duration timeout, I2cFraming framing) {
  std::array<std::uint8_t, 1> value{};
  SWARMLOC_TRY(read_registers(bus, addr7, reg, value, timeout, framing));
  return value[0];
}

// ---- I2cDevice ---------------------------------------------------------------------------

// Built only on the error path: a register read is too frequent to format a context for each.
Error I2cDevice::in_context(Error e, const std::string& what) const {
  std::string context = name_ + " at " + hex_byte(addr7_);
  if (!what.empty()) context += ": " + what;
  return std::move(e.with_context(context));
}

Status I2cDevice::transfer(std::span<const std::uint8_t> write, std::span<std::uint8_t> read) {
  if (auto s = bus_->transfer(addr7_, write, read, timeout_, framing_); !s)
    return in_context(std::move(s).error(), "");
  return {};
}

Status I2cDevice::read_registers(std::uint8_t reg, std::span<std::uint8_t> out) {
  Status s;
  for (unsigned attempt = 0; attempt <= read_retries_; ++attempt) {
    s = hal::read_registers(*bus_, addr7_, reg, out, timeout_, framing_);
    if (s || s.error().kind == ErrorKind::invalid_argument) break;
  }
  if (!s) return in_context(std::move(s).error(), "reading register " + hex_byte(reg));
  return {};
}

Result<std::uint8_t> I2cDevice::read_register(std::uint8_t reg) {
  std::array<std::uint8_t, 1> value{};
  SWARMLOC_TRY(read_registers(reg, value));
  return value[0];
}

Status I2cDevice::write_register(std::uint8_t reg, std::uint8_t value) {
  if (auto s = hal::write_register(*bus_, addr7_, reg, value, timeout_); !s)
    return in_context(std::move(s).error(),
                      "writing " + hex_byte(value) + " to register " + hex_byte(reg));
  return {};
}

}  // namespace swarmloc::hal
