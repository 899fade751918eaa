// In-memory ByteStream whose far side is a SimBus. With a ManualClock it is deterministic:
// a reply becomes readable at (write time + request wire time + Return Delay Time + reply
// wire time); a read_some whose deadline comes first advances the clock to the deadline and
// times out. With the SystemClock it behaves in real time.
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "swarmloc/dynamixel/sim/sim_bus.hpp"
#include "swarmloc/hal/byte_stream.hpp"
#include "swarmloc/hal/clock.hpp"

namespace swarmloc::dxl::sim {

class SimStream final : public hal::ByteStream {
 public:
  SimStream(SimBus& bus, hal::Clock& clock, std::uint32_t baud = 57600);

  // Test face: bytes that appear on the line at `at` (noise, a foreign master, ...).
  void push_bytes(std::vector<std::uint8_t> bytes, hal::TimePoint at);
  // A babbling line: junk arrives continuously at the line rate until switched off.
  void set_babble(bool on) { babble_ = on; }
  void set_baud(std::uint32_t baud) { baud_ = baud; }
  [[nodiscard]] std::uint32_t baud() const noexcept { return baud_; }
  [[nodiscard]] const std::vector<std::uint8_t>& last_written() const noexcept {
    return last_written_;
  }
  [[nodiscard]] std::string describe() const override { return "sim:dynamixel"; }

 protected:
  hal::Status do_write(std::span<const std::uint8_t> data) override;
  hal::Result<std::size_t> do_read_some(std::span<std::uint8_t> buffer,
                                        hal::TimePoint deadline) override;
  hal::Result<std::size_t> do_flush_input() override;

 private:
  SimBus& bus_;
  hal::Clock& clock_;
  std::uint32_t baud_;
  bool babble_ = false;
  std::uint8_t babble_byte_ = 0x11;
  std::deque<TimedBytes> pending_;  // ordered by ready time
  std::size_t offset_ = 0;          // consumed bytes of pending_.front()
  std::vector<std::uint8_t> last_written_;
};

}  // namespace swarmloc::dxl::sim
