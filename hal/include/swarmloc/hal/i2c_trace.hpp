// Tracing of I2C transfers: a decorator over any I2cBus (i2c-dev, MCP2221, the mock bus) that
// reports every transfer (address, bytes written, bytes read, framing, result) to a hook, so
// any program can show its bus traffic (`swarmloc lidar --trace`) without the driver's help.
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <span>
#include <string>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/i2c.hpp"

namespace swarmloc::hal {

// One finished transfer as the master saw it.
struct I2cTraceEvent {
  TimePoint time{};  // when the transfer returned
  std::uint8_t addr7 = 0;
  std::span<const std::uint8_t> written;
  std::span<const std::uint8_t> read;  // empty unless the transfer succeeded
  std::size_t read_requested = 0;
  I2cFraming framing = I2cFraming::stop_between;
  const Error* error = nullptr;  // nullptr = success
};

// "0x62 W [00 04] P", "0x62 W [8f] P R [01 2c] P" (STOP between), "0x62 W [8f] Sr R [01 2c] P",
// "0x40 W [] P" (address-only probe), "0x10 R (1 byte) nack: ..." (the error's describe()).
[[nodiscard]] std::string describe(const I2cTraceEvent& e);

using I2cTrace = std::function<void(const I2cTraceEvent&)>;

class TracingI2cBus final : public I2cBus {
 public:
  // `inner` must outlive this bus; `clock` timestamps the events.
  TracingI2cBus(I2cBus& inner, Clock& clock, I2cTrace trace)
      : inner_(inner), clock_(clock), trace_(std::move(trace)) {}

  Status transfer(std::uint8_t addr7, std::span<const std::uint8_t> write,
                  std::span<std::uint8_t> read, Duration timeout, I2cFraming framing) override;
  [[nodiscard]] std::string describe() const override { return inner_.describe(); }

 private:
  I2cBus& inner_;
  Clock& clock_;
  I2cTrace trace_;
};

// A hook that prints one line per transfer to `out`: seconds since `origin`, then describe().
[[nodiscard]] I2cTrace print_i2c_trace(std::ostream& out, TimePoint origin);

}  // namespace swarmloc::hal
