// The far side of a simulated Dynamixel bus: parses instruction packets, dispatches them to
// the simulated servos and produces their status packets with the time each one is complete
// on the wire (Return Delay Time + wire time at the servos' baud rate, in bus order).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

#include "swarmloc/dynamixel/protocol.hpp"
#include "swarmloc/dynamixel/sim/sim_xl430.hpp"
#include "swarmloc/hal/clock.hpp"

namespace swarmloc::dxl::sim {

struct TimedBytes {
  hal::TimePoint ready;  // when the last byte has arrived at the master
  std::vector<std::uint8_t> bytes;
};

class SimBus {
 public:
  SimBus() = default;
  // Adds a servo (replacing one with the same ID) and returns it for the test face.
  SimXl430& add(std::uint8_t id);
  SimXl430* servo(std::uint8_t id);
  void remove(std::uint8_t id);
  [[nodiscard]] std::vector<std::uint8_t> ids() const;

  // Bytes from the master whose last byte arrived at `t`, sent at `line_baud` (0 = whatever
  // the servos use; a servo set to another rate sees only noise and stays silent).
  std::vector<TimedBytes> receive(std::span<const std::uint8_t> bytes, hal::TimePoint t,
                                  std::uint32_t line_baud = 0);
  // Advances every servo's dynamics to `t`.
  void advance_to(hal::TimePoint t);

  [[nodiscard]] const ParserStats& parser_stats() const noexcept { return parser_.stats(); }

 private:
  void dispatch(const FrameView& f, hal::TimePoint t, std::uint32_t line_baud,
                std::vector<TimedBytes>& out);
  bool hears(const SimXl430& s, std::uint32_t line_baud) const;

  mutable std::mutex mutex_;
  std::map<std::uint8_t, std::unique_ptr<SimXl430>> servos_;
  FrameParser parser_{kMaxPacketLength};
  std::vector<std::uint8_t> unstuffed_;
};

}  // namespace swarmloc::dxl::sim
