#include "swarmloc/hal/i2c.hpp"

#include <array>

namespace swarmloc::hal {

Status write_register(I2cBus& bus, std::uint8_t addr7, std::uint8_t reg, std::uint8_t value,
                      Duration timeout) {
  const std::array<std::uint8_t, 2> burst{reg, value};
  return bus.transfer(addr7, burst, {}, timeout);
}

Status read_registers(I2cBus& bus, std::uint8_t addr7, std::uint8_t reg,
                      std::span<std::uint8_t> out, Duration timeout, I2cFraming framing) {
  const std::array<std::uint8_t, 1> pointer{reg};
  return bus.transfer(addr7, pointer, out, timeout, framing);
}

Result<std::uint8_t> read_register(I2cBus& bus, std::uint8_t addr7, std::uint8_t reg,
                                   Duration timeout, I2cFraming framing) {
  std::array<std::uint8_t, 1> value{};
  if (auto r = read_registers(bus, addr7, reg, value, timeout, framing); !r) return std::move(r).error();
  return value[0];
}

}  // namespace swarmloc::hal
