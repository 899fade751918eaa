// Dynamixel Protocol 2.0 codec: framing, CRC-16, byte stuffing, status decoding, and a
// resynchronising frame parser. Byte layout from the ROBOTIS e-manual "Protocol 2.0":
//   FF FF FD 00 | ID | LEN_L LEN_H | INST | PARAM... | CRC_L CRC_H,  LEN = 1 + N + 2 (+1 ERR)
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "swarmloc/hal/result.hpp"

namespace swarmloc::dxl {

inline constexpr std::uint8_t kBroadcastId = 0xFE;
inline constexpr std::uint8_t kMaxId = 252;        // 0xFD and 0xFF are never IDs (header bytes)
inline constexpr std::size_t kHeaderSize = 7;      // FF FF FD 00 ID LEN_L LEN_H
inline constexpr std::size_t kMinStatusSize = 11;  // header + INST + ERR + CRC
// LEN counts instruction, parameters and CRC; the SDK's RXPACKET_MAX_LEN is 1024 as well.
inline constexpr std::size_t kMaxPacketLength = 1024;

enum class Instruction : std::uint8_t {
  ping = 0x01,
  read = 0x02,
  write = 0x03,
  reg_write = 0x04,
  action = 0x05,
  factory_reset = 0x06,
  reboot = 0x08,
  clear = 0x10,
  control_table_backup = 0x20,
  status = 0x55,
  sync_read = 0x82,
  sync_write = 0x83,
  fast_sync_read = 0x8A,
  bulk_read = 0x92,
  bulk_write = 0x93,
  fast_bulk_read = 0x9A,
};
std::string_view to_string(Instruction ins) noexcept;

// Error byte of a status packet: bit 7 = Alert (see Hardware Error Status, address 70),
// bits 6..0 = the result of the instruction.
inline constexpr std::uint8_t kAlertBit = 0x80;
enum class ServoError : std::uint8_t {
  none = 0,
  result_fail = 1,  // failed to process the instruction
  instruction = 2,  // undefined instruction, or Action without Reg Write
  crc = 3,          // the servo saw a CRC mismatch in our packet
  data_range = 4,   // value outside min/max
  data_length = 5,  // write shorter than the item
  data_limit = 6,   // value outside the configured limit
  access = 7,       // read-only/undefined address, or EEPROM written while torque is on
};
std::string_view to_string(ServoError e) noexcept;  // "Access Error"
std::string_view explain(ServoError e) noexcept;    // one sentence for humans

// Factory Reset (0x06) option byte.
enum class ResetMode : std::uint8_t { all = 0xFF, keep_id = 0x01, keep_id_and_baud = 0x02 };

// CRC-16/UMTS (poly 0x8005, init 0, MSB first, no reflection), e-manual "CRC".
std::uint16_t crc16(std::span<const std::uint8_t> data, std::uint16_t crc = 0) noexcept;

// Appends `body` with byte stuffing: after every FF FF FD an extra FD is inserted.
void append_stuffed(std::vector<std::uint8_t>& out, std::span<const std::uint8_t> body);
// Removes the stuffing (the FD following FF FF FD) from a received field.
std::vector<std::uint8_t> unstuff(std::span<const std::uint8_t> body);
void unstuff_into(std::span<const std::uint8_t> body, std::vector<std::uint8_t>& out);

// Builds a complete instruction packet (stuffed, LEN and CRC filled in) into `out`.
void encode_instruction_into(std::vector<std::uint8_t>& out, std::uint8_t id, Instruction ins,
                             std::span<const std::uint8_t> params);
std::vector<std::uint8_t> encode_instruction(std::uint8_t id, Instruction ins,
                                             std::span<const std::uint8_t> params = {});
// Builds a status packet (what a servo sends); `stuff` = false only for Fast Sync/Bulk Read.
std::vector<std::uint8_t> encode_status(std::uint8_t id, std::uint8_t error,
                                        std::span<const std::uint8_t> params, bool stuff = true);

// Little-endian helpers (every multi-byte field of the protocol is little-endian).
inline void put_u16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v & 0xFF));
  out.push_back(static_cast<std::uint8_t>(v >> 8));
}
void put_le(std::vector<std::uint8_t>& out, std::uint32_t v, std::size_t size);
std::uint32_t get_le(std::span<const std::uint8_t> bytes) noexcept;  // 1..4 bytes
// Sign-extends a `size`-byte little-endian value (Present Load, Present Velocity, ...).
std::int64_t get_le_signed(std::span<const std::uint8_t> bytes) noexcept;

// One complete, CRC-checked frame as it was on the wire. `body` is the still-stuffed field
// between the instruction byte and the CRC; it stays valid until the parser is next used.
struct FrameView {
  std::uint8_t id = 0;
  std::uint8_t instruction = 0;
  std::span<const std::uint8_t> body;
  std::span<const std::uint8_t> raw;  // the whole frame, header to CRC
};

struct ParserStats {
  std::uint64_t frames = 0;
  std::uint64_t garbage_bytes = 0;  // bytes skipped while looking for a header
  std::uint64_t crc_errors = 0;
  std::uint64_t bad_headers = 0;  // header found but reserved/ID/LEN impossible
};

// Streaming parser. It finds FF FF FD 00 (never FF FF FD FD), validates ID and LEN against
// `max_length` BEFORE waiting for the body, waits for exactly LEN more bytes and checks the
// CRC. On any failure it drops one byte and searches again, so a real packet hidden behind a
// corrupt one is still found. Nothing is ever read past the declared length of a frame.
class FrameParser {
 public:
  explicit FrameParser(std::size_t max_length = kMaxPacketLength) : max_length_(max_length) {}

  // The largest LEN accepted; anything larger is treated as a corrupt header.
  void set_max_length(std::size_t max_length) noexcept { max_length_ = max_length; }
  [[nodiscard]] std::size_t max_length() const noexcept { return max_length_; }

  void feed(std::span<const std::uint8_t> bytes);
  // The next valid frame, or nullopt when more bytes are needed.
  std::optional<FrameView> next();
  void clear() noexcept;
  [[nodiscard]] std::size_t buffered() const noexcept { return buf_.size() - pos_ - consume_; }
  [[nodiscard]] const ParserStats& stats() const noexcept { return stats_; }

 private:
  void drop_consumed();
  std::vector<std::uint8_t> buf_;
  std::size_t pos_ = 0;      // start of unparsed data
  std::size_t consume_ = 0;  // bytes of the frame handed out by the last next()
  std::size_t max_length_;
  ParserStats stats_;
};

// A decoded status packet.
struct StatusPacket {
  std::uint8_t id = 0;
  std::uint8_t error = 0;  // raw error byte
  std::vector<std::uint8_t> params;

  [[nodiscard]] bool alert() const noexcept { return (error & kAlertBit) != 0; }
  [[nodiscard]] ServoError servo_error() const noexcept {
    return static_cast<ServoError>(error & 0x7F);
  }
  [[nodiscard]] bool ok() const noexcept { return servo_error() == ServoError::none; }
};

// Decodes a status frame (instruction 0x55): unstuffs and splits off the error byte.
hal::Result<StatusPacket> decode_status(const FrameView& frame);
void decode_status_into(const FrameView& frame, StatusPacket& out);

// Human text for an error byte, e.g. "Access Error (7): ... [alert: hardware error]".
std::string describe_error_byte(std::uint8_t error);

// Time one byte takes on the wire: 1 start + 8 data + 1 stop bit.
inline constexpr std::int64_t wire_time_ns(std::size_t bytes, std::uint32_t baud) noexcept {
  return baud == 0
             ? 0
             : static_cast<std::int64_t>(
                   (static_cast<unsigned long long>(bytes) * 10ULL * 1'000'000'000ULL + baud - 1) /
                   baud);
}

// Baud Rate (8) register codes of the X series; nullopt for an unknown code or rate.
std::optional<std::uint32_t> baud_from_code(std::uint8_t code) noexcept;
std::optional<std::uint8_t> code_from_baud(std::uint32_t baud) noexcept;

}  // namespace swarmloc::dxl
