#include "swarmloc/hal/i2c_trace.hpp"

#include <cstdio>
#include <ostream>

#include "swarmloc/hal/hex.hpp"

namespace swarmloc::hal {

std::string describe(const I2cTraceEvent& e) {
  std::string s = hex_byte(e.addr7);
  const bool has_write = !e.written.empty() || e.read_requested == 0;
  if (has_write) s += " W " + hex_list(e.written);
  if (e.read_requested > 0) {
    if (has_write) s += e.framing == I2cFraming::repeated_start ? " Sr" : " P";
    s += " R ";
    if (e.error)
      s += "(" + std::to_string(e.read_requested) + (e.read_requested == 1 ? " byte)" : " bytes)");
    else
      s += hex_list(e.read);
  }
  if (e.error) return s + " " + e.error->describe();
  return s + " P";
}

Status TracingI2cBus::transfer(std::uint8_t addr7, std::span<const std::uint8_t> write,
                               std::span<std::uint8_t> read, Duration timeout, I2cFraming framing) {
  Status s = inner_.transfer(addr7, write, read, timeout, framing);
  if (trace_) {
    I2cTraceEvent e;
    e.time = clock_.now();
    e.addr7 = addr7;
    e.written = write;
    e.read_requested = read.size();
    e.framing = framing;
    if (s)
      e.read = read;
    else
      e.error = &s.error();
    trace_(e);
  }
  return s;
}

I2cTrace print_i2c_trace(std::ostream& out, TimePoint origin) {
  return [&out, origin](const I2cTraceEvent& e) {
    char stamp[32];
    std::snprintf(stamp, sizeof stamp, "%11.6f",
                  std::chrono::duration<double>(e.time - origin).count());
    // One write per line, flushed: the trace must survive a crash or a hang right after it.
    out << stamp << " i2c " << describe(e) << std::endl;
  };
}

}  // namespace swarmloc::hal
