// A byte stream (serial port, pty, in-memory pipe): public wrapper keeps the statistics,
// backends implement the protected raw I/O (after ArduPilot's UARTDriver).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <utility>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::hal {

struct StreamStats {
  std::uint64_t bytes_written = 0;
  std::uint64_t bytes_read = 0;
  std::uint64_t read_timeouts = 0;
  std::uint64_t flushed_bytes = 0;  // bytes discarded by flush_input, when the backend knows
};

// Which way a traced chunk went: handed to the driver (tx) or received from it (rx).
enum class TraceDirection : std::uint8_t { tx, rx };
// Sees every chunk a stream writes or reads, in wire order: the hook under `--trace`, so a
// protocol decoder or a hex dump can watch any program's port without the program's help.
using ByteTrace = std::function<void(TraceDirection, std::span<const std::uint8_t>)>;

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

  // Called after every successful write (tx, the whole buffer) and read_some (rx, the bytes
  // stored); bytes discarded by flush_input are never seen. An empty function turns it off.
  void set_trace(ByteTrace trace) { trace_ = std::move(trace); }

 protected:
  virtual Status do_write(std::span<const std::uint8_t> data) = 0;
  virtual Result<std::size_t> do_read_some(std::span<std::uint8_t> buffer, TimePoint deadline) = 0;
  virtual Result<std::size_t> do_flush_input() = 0;  // returns bytes discarded if known

 private:
  StreamStats stats_;
  ByteTrace trace_;
};

}  // namespace swarmloc::hal
