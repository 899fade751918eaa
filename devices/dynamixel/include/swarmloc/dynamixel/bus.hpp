// Protocol 2.0 bus master over any hal::ByteStream (termios port, pty, in-memory simulator).
//
// Every transaction has one ABSOLUTE deadline computed from the baud rate, the packet sizes,
// the worst-case Return Delay Time and the adapter's latency (FTDI latency timer), so a missing
// servo costs a few milliseconds, not a fixed 34 ms, and a babbling port cannot stretch it.
// Waiting blocks in the stream's read_some (poll with the remaining time), never spins.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "swarmloc/dynamixel/protocol.hpp"
#include "swarmloc/hal/byte_stream.hpp"
#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::dxl {

struct BusOptions {
  std::uint32_t baud = 57600;  // X-series factory default (Baud Rate code 1)
  // Latency of the USB adapter: the FTDI chip of the U2D2 holds received bytes up to its
  // latency timer (16 ms by default, 1 ms with the udev rule) before sending them to the host.
  hal::Duration adapter_latency{0};
  // Slack for host scheduling, added once per transaction.
  hal::Duration margin{std::chrono::milliseconds(4)};
  // Replaces the computed reply window when set (the CLI's --timeout-ms).
  std::optional<hal::Duration> fixed_timeout;
  // Extra attempts after a timeout, a corrupt reply or a servo-reported CRC error.
  int retries = 2;
  // Return Delay Time (9) is 0..254 x 2 us: assume the worst unless told otherwise.
  hal::Duration max_return_delay{std::chrono::microseconds(508)};
  // Status Return Level (68) the servos are configured with: 2 = every instruction is
  // answered, 1 = only Ping and Read, 0 = only Ping.
  std::uint8_t status_return_level = 2;
  // Input is flushed before a request whenever the previous transaction did not end cleanly
  // (timeout, corrupt or stray packet, leftover bytes, unanswered instruction). After a clean
  // one nothing stale can be pending on a sane bus, so the flush (a system call) is skipped;
  // set this to flush before every request anyway (e.g. while hunting duplicate IDs).
  bool always_flush = false;
};

struct PingInfo {
  std::uint8_t id = 0;
  std::uint16_t model = 0;  // 1060 for the XL430-W250
  std::uint8_t firmware = 0;
  std::uint8_t error = 0;  // error byte of the reply (the alert bit may be set)
  [[nodiscard]] bool alert() const noexcept { return (error & kAlertBit) != 0; }
};

// A status reply. The transport succeeded; the servo may still have refused (servo_error())
// and may report a hardware problem beside valid data (alert()).
struct Reply {
  std::uint8_t id = 0;
  std::uint8_t error = 0;
  std::vector<std::uint8_t> data;
  bool confirmed = true;  // false when no status packet is expected (broadcast, SRL < 2)

  [[nodiscard]] bool alert() const noexcept { return (error & kAlertBit) != 0; }
  [[nodiscard]] ServoError servo_error() const noexcept {
    return static_cast<ServoError>(error & 0x7F);
  }
  [[nodiscard]] bool ok() const noexcept { return servo_error() == ServoError::none; }
  [[nodiscard]] std::uint32_t value() const noexcept { return get_le(data); }
  [[nodiscard]] std::int64_t signed_value() const noexcept { return get_le_signed(data); }
  // The servo's refusal as an Error (kind protocol), naming the ID and the reason.
  [[nodiscard]] hal::Status check() const;
};

struct IdResult {
  std::uint8_t id = 0;
  hal::Result<Reply> reply;
};

struct BulkReadItem {
  std::uint8_t id = 0;
  std::uint16_t address = 0;
  std::uint16_t length = 0;
};
struct BulkWriteItem {
  std::uint8_t id = 0;
  std::uint16_t address = 0;
  std::vector<std::uint8_t> data;
};
struct SyncWriteItem {
  std::uint8_t id = 0;
  std::vector<std::uint8_t> data;  // exactly `length` bytes
};

struct BusStats {
  std::uint64_t transactions = 0;
  std::uint64_t retries = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t corrupt_replies = 0;  // CRC failures and impossible headers
  std::uint64_t stray_packets = 0;    // valid packets nobody asked for (other ID, stale reply)
  std::uint64_t drained_bytes = 0;    // late bytes discarded after a failed transaction
};

class Bus {
 public:
  Bus(hal::ByteStream& stream, hal::Clock& clock, BusOptions options = {});

  [[nodiscard]] const BusOptions& options() const noexcept { return options_; }
  void set_options(const BusOptions& options);
  [[nodiscard]] BusStats stats() const;
  [[nodiscard]] hal::ByteStream& stream() noexcept { return stream_; }
  // Size of the last instruction packet sent (to wait for an unanswered one to leave).
  [[nodiscard]] std::size_t last_request_bytes() const noexcept { return last_request_bytes_; }

  // Time allowed, after the request has been handed to the driver, for `replies` status
  // packets totalling `reply_bytes` to arrive: request wire time + per reply (return delay +
  // wire time) + adapter latency + margin. Exposed so tests can check the deadline.
  [[nodiscard]] hal::Duration reply_window(std::size_t request_bytes, std::size_t reply_bytes,
                                           std::size_t replies) const;

  hal::Result<PingInfo> ping(std::uint8_t id);
  // Broadcast ping: every servo answers in ID order. Waits for the slots of IDs 0..max_id.
  hal::Result<std::vector<PingInfo>> scan(std::uint8_t max_id = kMaxId);

  hal::Result<Reply> read(std::uint8_t id, std::uint16_t address, std::uint16_t length);
  hal::Result<Reply> write(std::uint8_t id, std::uint16_t address,
                           std::span<const std::uint8_t> data);
  hal::Result<Reply> reg_write(std::uint8_t id, std::uint16_t address,
                               std::span<const std::uint8_t> data);
  hal::Result<Reply> action(std::uint8_t id);
  hal::Result<Reply> reboot(std::uint8_t id);
  hal::Result<Reply> factory_reset(std::uint8_t id, ResetMode mode);
  // Clear (0x10) option 1: reset the multi-turn revolution count (only while stopped).
  hal::Result<Reply> clear_multi_turn(std::uint8_t id);

  // Group reads report one result per ID, in the order asked: a missing servo fails only its
  // own entry. The outer Result fails only for bad arguments or a failed write.
  hal::Result<std::vector<IdResult>> sync_read(std::uint16_t address, std::uint16_t length,
                                               std::span<const std::uint8_t> ids);
  // Fast Sync Read (0x8A): one combined, unstuffed reply; every slot is checked by its ID
  // and its running CRC.
  hal::Result<std::vector<IdResult>> fast_sync_read(std::uint16_t address, std::uint16_t length,
                                                    std::span<const std::uint8_t> ids);
  hal::Result<std::vector<IdResult>> bulk_read(std::span<const BulkReadItem> items);
  hal::Status sync_write(std::uint16_t address, std::uint16_t length,
                         std::span<const SyncWriteItem> items);
  hal::Status bulk_write(std::span<const BulkWriteItem> items);

 private:
  struct Want {
    std::uint8_t id;
    std::size_t params;  // parameter count of a successful reply
  };
  enum class Answer { all, ping_read, ping_only };

  hal::Result<Reply> transact(std::uint8_t id, Instruction ins,
                              std::span<const std::uint8_t> params, std::size_t reply_params,
                              Answer answered_at);
  // Sync/Fast Sync (all items share address and length) or Bulk Read, retrying only the IDs
  // whose reply was missing or corrupt.
  hal::Result<std::vector<IdResult>> group_read(Instruction ins, std::vector<BulkReadItem> items);
  hal::Status send(std::uint8_t id, Instruction ins, std::span<const std::uint8_t> params);
  // Waits until every `wants[i]` has a reply in `got[i]` or the deadline passes.
  hal::Status collect(std::span<const Want> wants, std::vector<std::optional<Reply>>& got,
                      hal::TimePoint deadline, std::uint64_t& corrupt_seen);
  hal::Status collect_fast(std::span<const Want> wants, std::uint16_t length,
                           std::vector<std::optional<Reply>>& got, hal::TimePoint deadline,
                           std::uint64_t& corrupt_seen);
  hal::Status read_more(hal::TimePoint deadline, bool& timed_out);
  void drain_if_needed();
  [[nodiscard]] hal::TimePoint deadline_after_send(std::size_t reply_bytes,
                                                   std::size_t replies) const;
  [[nodiscard]] bool answers(Answer a) const noexcept;
  static hal::Error missing_error(std::uint8_t id, Instruction ins, std::uint64_t corrupt_seen,
                                  hal::Duration waited);

  hal::ByteStream& stream_;
  hal::Clock& clock_;
  BusOptions options_;
  mutable std::mutex mutex_;
  FrameParser parser_;
  BusStats stats_;
  bool need_drain_ = false;
  // True after a transaction that consumed exactly what it expected: nothing stale can be
  // buffered, so the next one skips the flush (one system call less per transaction).
  bool input_clean_ = false;
  std::size_t last_request_bytes_ = 0;
  hal::TimePoint last_send_time_{};
  std::vector<std::uint8_t> tx_;
  std::vector<std::uint8_t> params_;
  std::array<std::uint8_t, 512> rx_{};
  StatusPacket scratch_;
};

}  // namespace swarmloc::dxl
