// A byte stream (serial port, pty, in-memory pipe): public wrapper keeps the statistics,
// backends implement the protected raw I/O (after ArduPilot's UARTDriver).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::hal {

struct StreamStats {
  std::uint64_t bytes_written = 0;
  std::uint64_t bytes_read = 0;
  std::uint64_t read_timeouts = 0;
  std::uint64_t flushed_bytes = 0;  // bytes discarded by flush_input, when the backend knows
};

class ByteStream {
 public:
  virtual ~ByteStream() = default;

  // Writes every byte or fails; returns when the bytes are handed to the driver.
  Status write(std::span<const std::uint8_t> data);
  // Blocks (no busy-waiting) until at least one byte is available or `deadline` passes;
  // returns how many bytes were stored (>= 1), or timeout. The deadline is absolute, so a
  // babbling peer cannot stretch it.
  Result<std::size_t> read_some(std::span<std::uint8_t> buffer, TimePoint deadline);
  // Discards everything received and not yet read (stale replies of an earlier request).
  Status flush_input();

  [[nodiscard]] const StreamStats& stats() const noexcept { return stats_; }
  [[nodiscard]] virtual std::string describe() const = 0;

 protected:
  virtual Status do_write(std::span<const std::uint8_t> data) = 0;
  virtual Result<std::size_t> do_read_some(std::span<std::uint8_t> buffer, TimePoint deadline) = 0;
  virtual Result<std::size_t> do_flush_input() = 0;  // returns bytes discarded if known

 private:
  StreamStats stats_;
};

}  // namespace swarmloc::hal
