// Linux i2c-dev backend of I2cBus (/dev/i2c-N): I2C_FUNCS checked at open, I2C_RDWR for every
// transfer. Repeated-start framing is one I2C_RDWR with two messages; stop_between (the
// LIDAR-Lite v3) is two I2C_RDWR calls with one message each, so the adapter sends a STOP
// after the register pointer write.
//
// No transfer sets I2C_TIMEOUT: it is adapter-wide (i2c-dev writes adapter->timeout, shared
// by every user of the bus, kernel drivers included) and many adapter drivers ignore it.
// Each I2C_RDWR is bounded by the adapter driver itself (adapter->timeout, 1 s unless the
// driver sets another, i2c_register_adapter; plus its retries). The `timeout` a caller passes
// is honoured by the caller's own deadline between transfers (the LIDAR-Lite driver's busy
// polling), not inside one transfer.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "swarmloc/hal/i2c.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::hal::sys {

// Errors: not_found (no such node: is i2c-dev loaded?), io/EACCES (not in group i2c),
// unsupported (not an i2c-dev node, or an SMBus-only adapter without plain I2C transfers).
Result<std::unique_ptr<I2cBus>> open_i2c_dev(const std::string& path);

// ---- The seam under the backend: exactly the kernel calls it makes, so the framing, address
// checks and errno mapping are tested without an adapter. ----

// Adapter functionality bits (linux/i2c.h I2C_FUNC_*), the ones the backend looks at.
inline constexpr unsigned long kI2cFuncI2c = 0x00000001;         // I2C_FUNC_I2C: I2C_RDWR works
inline constexpr unsigned long kI2cFuncNoStart = 0x00000010;     // I2C_FUNC_NOSTART
inline constexpr unsigned long kI2cFuncSmbusQuick = 0x00010000;  // I2C_FUNC_SMBUS_QUICK

// One struct i2c_msg: `data.size()` bytes written to, or read from, `addr7`.
struct I2cMessage {
  std::uint8_t addr7 = 0;
  bool read = false;
  std::span<std::uint8_t> data;
};

class I2cDevKernel {
 public:
  virtual ~I2cDevKernel() = default;
  virtual Result<unsigned long> functionality() = 0;  // ioctl I2C_FUNCS
  // ioctl I2C_RDWR: the messages as one combined transaction (repeated STARTs, one STOP).
  virtual Status rdwr(std::span<const I2cMessage> messages) = 0;
  [[nodiscard]] virtual std::string path() const = 0;
};

// The backend over any kernel seam (open_i2c_dev uses the real one). Checks functionality.
Result<std::unique_ptr<I2cBus>> make_i2c_dev_bus(std::unique_ptr<I2cDevKernel> kernel);

// i2c-dev refuses messages longer than this (drivers/i2c/i2c-dev.c, i2cdev_ioctl_rdwr).
inline constexpr std::size_t kI2cDevMaxMessageBytes = 8192;

}  // namespace swarmloc::hal::sys
