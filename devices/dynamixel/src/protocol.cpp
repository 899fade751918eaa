#include "swarmloc/dynamixel/protocol.hpp"

#include <algorithm>
#include <array>
#include <cstring>

namespace swarmloc::dxl {

std::string_view to_string(Instruction ins) noexcept {
  switch (ins) {
    case Instruction::ping:
      return "ping";
    case Instruction::read:
      return "read";
    case Instruction::write:
      return "write";
    case Instruction::reg_write:
      return "reg_write";
    case Instruction::action:
      return "action";
    case Instruction::factory_reset:
      return "factory_reset";
    case Instruction::reboot:
      return "reboot";
    case Instruction::clear:
      return "clear";
    case Instruction::control_table_backup:
      return "control_table_backup";
    case Instruction::status:
      return "status";
    case Instruction::sync_read:
      return "sync_read";
    case Instruction::sync_write:
      return "sync_write";
    case Instruction::fast_sync_read:
      return "fast_sync_read";
    case Instruction::bulk_read:
      return "bulk_read";
    case Instruction::bulk_write:
      return "bulk_write";
    case Instruction::fast_bulk_read:
      return "fast_bulk_read";
  }
  return "unknown instruction";
}

std::string_view to_string(ServoError e) noexcept {
  switch (e) {
    case ServoError::none:
      return "OK";
    case ServoError::result_fail:
      return "Result Fail";
    case ServoError::instruction:
      return "Instruction Error";
    case ServoError::crc:
      return "CRC Error";
    case ServoError::data_range:
      return "Data Range Error";
    case ServoError::data_length:
      return "Data Length Error";
    case ServoError::data_limit:
      return "Data Limit Error";
    case ServoError::access:
      return "Access Error";
  }
  return "unknown error";
}

std::string_view explain(ServoError e) noexcept {
  switch (e) {
    case ServoError::none:
      return "the instruction was executed";
    case ServoError::result_fail:
      return "the servo failed to process the instruction";
    case ServoError::instruction:
      return "undefined instruction, or Action without a registered Reg Write";
    case ServoError::crc:
      return "the servo received our packet with a CRC mismatch";
    case ServoError::data_range:
      return "the value is outside the item's range";
    case ServoError::data_length:
      return "the data is shorter than the control-table item";
    case ServoError::data_limit:
      return "the value is outside the configured limit";
    case ServoError::access:
      return "read-only or undefined address, or an EEPROM item written while torque is on";
  }
  return "the servo returned an undefined error number";
}

namespace {

// Table for the MSB-first CRC-16 with polynomial 0x8005, generated at compile time.
constexpr std::array<std::uint16_t, 256> make_crc_table() {
  std::array<std::uint16_t, 256> t{};
  for (unsigned i = 0; i < 256; ++i) {
    std::uint16_t c = static_cast<std::uint16_t>(i << 8);
    for (int b = 0; b < 8; ++b)
      c = static_cast<std::uint16_t>((c & 0x8000) ? (c << 1) ^ 0x8005 : (c << 1));
    t[i] = c;
  }
  return t;
}
constexpr auto kCrcTable = make_crc_table();

}  // namespace

std::uint16_t crc16(std::span<const std::uint8_t> data, std::uint16_t crc) noexcept {
  for (std::uint8_t b : data)
    crc = static_cast<std::uint16_t>((crc << 8) ^ kCrcTable[((crc >> 8) ^ b) & 0xFF]);
  return crc;
}

void append_stuffed(std::vector<std::uint8_t>& out, std::span<const std::uint8_t> body) {
  int run = 0;  // how much of FF FF FD the last bytes matched (0, 1 = FF, 2 = FF FF)
  for (std::uint8_t b : body) {
    out.push_back(b);
    if (run == 2 && b == 0xFD) {
      out.push_back(0xFD);
      run = 0;
    } else if (b == 0xFF) {
      run = run >= 1 ? 2 : 1;
    } else {
      run = 0;
    }
  }
}

void unstuff_into(std::span<const std::uint8_t> body, std::vector<std::uint8_t>& out) {
  out.clear();
  out.reserve(body.size());
  int run = 0;
  for (std::size_t i = 0; i < body.size(); ++i) {
    const std::uint8_t b = body[i];
    out.push_back(b);
    if (run == 2 && b == 0xFD) {
      if (i + 1 < body.size() && body[i + 1] == 0xFD) ++i;  // the inserted FD
      run = 0;
    } else if (b == 0xFF) {
      run = run >= 1 ? 2 : 1;
    } else {
      run = 0;
    }
  }
}

std::vector<std::uint8_t> unstuff(std::span<const std::uint8_t> body) {
  std::vector<std::uint8_t> out;
  unstuff_into(body, out);
  return out;
}

namespace {

void finish_packet(std::vector<std::uint8_t>& out) {
  // LEN = everything after the length field, including the CRC still to come.
  const std::size_t len = out.size() - kHeaderSize + 2;
  out[5] = static_cast<std::uint8_t>(len & 0xFF);
  out[6] = static_cast<std::uint8_t>(len >> 8);
  put_u16(out, crc16(out));
}

void start_packet(std::vector<std::uint8_t>& out, std::uint8_t id, std::uint8_t ins) {
  // resize + stores: GCC 12 warns falsely on insert() of a braced list here.
  out.resize(8);
  out[0] = 0xFF;
  out[1] = 0xFF;
  out[2] = 0xFD;
  out[3] = 0x00;
  out[4] = id;
  out[5] = 0x00;
  out[6] = 0x00;
  out[7] = ins;
}

}  // namespace

void encode_instruction_into(std::vector<std::uint8_t>& out, std::uint8_t id, Instruction ins,
                             std::span<const std::uint8_t> params) {
  start_packet(out, id, static_cast<std::uint8_t>(ins));
  append_stuffed(out, params);
  finish_packet(out);
}

std::vector<std::uint8_t> encode_instruction(std::uint8_t id, Instruction ins,
                                             std::span<const std::uint8_t> params) {
  std::vector<std::uint8_t> out;
  out.reserve(params.size() + 12);
  encode_instruction_into(out, id, ins, params);
  return out;
}

std::vector<std::uint8_t> encode_status(std::uint8_t id, std::uint8_t error,
                                        std::span<const std::uint8_t> params, bool stuff) {
  std::vector<std::uint8_t> out;
  out.reserve(params.size() + 12);
  start_packet(out, id, static_cast<std::uint8_t>(Instruction::status));
  out.push_back(error);
  if (stuff)
    append_stuffed(out, params);
  else
    out.insert(out.end(), params.begin(), params.end());
  finish_packet(out);
  return out;
}

void put_le(std::vector<std::uint8_t>& out, std::uint32_t v, std::size_t size) {
  for (std::size_t i = 0; i < size; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

std::uint32_t get_le(std::span<const std::uint8_t> bytes) noexcept {
  std::uint32_t v = 0;
  const std::size_t n = std::min<std::size_t>(bytes.size(), 4);
  for (std::size_t i = 0; i < n; ++i) v |= static_cast<std::uint32_t>(bytes[i]) << (8 * i);
  return v;
}

std::int64_t get_le_signed(std::span<const std::uint8_t> bytes) noexcept {
  const std::size_t n = std::min<std::size_t>(bytes.size(), 4);
  if (n == 0) return 0;
  const std::uint32_t v = get_le(bytes);
  const unsigned bits = static_cast<unsigned>(8 * n);
  if (bits == 32) return static_cast<std::int32_t>(v);
  const std::uint32_t sign = 1U << (bits - 1);
  return static_cast<std::int64_t>(v ^ sign) - static_cast<std::int64_t>(sign);
}

// ---- parser -------------------------------------------------------------------------------

void FrameParser::drop_consumed() {
  pos_ += consume_;
  consume_ = 0;
  if (pos_ >= buf_.size()) {
    buf_.clear();
    pos_ = 0;
  } else if (pos_ > 4096) {
    buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(pos_));
    pos_ = 0;
  }
}

void FrameParser::feed(std::span<const std::uint8_t> bytes) {
  drop_consumed();
  buf_.insert(buf_.end(), bytes.begin(), bytes.end());
}

void FrameParser::clear() noexcept {
  buf_.clear();
  pos_ = 0;
  consume_ = 0;
}

std::optional<FrameView> FrameParser::next() {
  drop_consumed();
  for (;;) {
    const std::size_t size = buf_.size();
    // Find FF FF FD.
    std::size_t i = pos_;
    bool found = false;
    while (i + 3 <= size) {
      const void* p = std::memchr(buf_.data() + i, 0xFF, size - i);
      if (p == nullptr) {
        i = size;
        break;
      }
      i = static_cast<std::size_t>(static_cast<const std::uint8_t*>(p) - buf_.data());
      if (i + 3 > size) break;
      if (buf_[i + 1] == 0xFF && buf_[i + 2] == 0xFD) {
        found = true;
        break;
      }
      ++i;
    }
    if (!found) {
      // Keep a trailing FF or FF FF: it may be the start of the next header.
      std::size_t keep = 0;
      if (size - pos_ >= 1 && buf_[size - 1] == 0xFF) keep = 1;
      if (keep == 1 && size - pos_ >= 2 && buf_[size - 2] == 0xFF) keep = 2;
      stats_.garbage_bytes += size - pos_ - keep;
      pos_ = size - keep;
      return std::nullopt;
    }
    stats_.garbage_bytes += i - pos_;
    pos_ = i;
    if (size - pos_ < kHeaderSize) return std::nullopt;

    const std::uint8_t* h = buf_.data() + pos_;
    const std::uint8_t id = h[4];
    const std::size_t len = static_cast<std::size_t>(h[5]) | (static_cast<std::size_t>(h[6]) << 8);
    // Reserved must be 0 (FF FF FD FD is stuffed data, not a header); 0xFD/0xFF are never IDs;
    // LEN is checked against the largest frame the caller can expect BEFORE anything is read
    // into a buffer for it (DynamixelSDK reads LEN+7 bytes into an 11-byte stack buffer first).
    if (h[3] != 0x00 || id == 0xFD || id == 0xFF || len < 3 || len > max_length_) {
      ++stats_.bad_headers;
      ++stats_.garbage_bytes;
      ++pos_;
      continue;
    }
    const std::size_t total = kHeaderSize + len;
    if (size - pos_ < total) return std::nullopt;
    const std::uint16_t want = static_cast<std::uint16_t>(h[total - 2] | (h[total - 1] << 8));
    if (crc16({h, total - 2}) != want) {
      ++stats_.crc_errors;
      ++stats_.garbage_bytes;
      ++pos_;
      continue;
    }
    FrameView f;
    f.id = id;
    f.instruction = h[7];
    f.body = {h + 8, len - 3};
    f.raw = {h, total};
    consume_ = total;
    ++stats_.frames;
    return f;
  }
}

void decode_status_into(const FrameView& frame, StatusPacket& out) {
  out.id = frame.id;
  unstuff_into(frame.body, out.params);
  out.error = out.params.empty() ? 0 : out.params.front();
  if (!out.params.empty()) out.params.erase(out.params.begin());
}

hal::Result<StatusPacket> decode_status(const FrameView& frame) {
  if (frame.instruction != static_cast<std::uint8_t>(Instruction::status))
    return hal::make_error(hal::ErrorKind::protocol, "frame from ID " + std::to_string(frame.id) +
                                                         " is not a status packet (instruction " +
                                                         std::to_string(frame.instruction) + ")");
  if (frame.body.empty())
    return hal::make_error(
        hal::ErrorKind::protocol,
        "status packet from ID " + std::to_string(frame.id) + " has no error byte");
  StatusPacket p;
  decode_status_into(frame, p);
  return p;
}

std::string describe_error_byte(std::uint8_t error) {
  const auto e = static_cast<ServoError>(error & 0x7F);
  std::string s;
  if (e != ServoError::none || (error & kAlertBit) == 0) {
    s = std::string(to_string(e)) + " (" + std::to_string(error & 0x7F) +
        "): " + std::string(explain(e));
  }
  if (error & kAlertBit) {
    if (!s.empty()) s += "; ";
    s += "alert: the servo has a hardware error (read hardware_error_status)";
  }
  return s;
}

std::optional<std::uint32_t> baud_from_code(std::uint8_t code) noexcept {
  static constexpr std::array<std::uint32_t, 8> kRates{9600,      57600,     115200,    1'000'000,
                                                       2'000'000, 3'000'000, 4'000'000, 4'500'000};
  if (code >= kRates.size()) return std::nullopt;
  return kRates[code];
}

std::optional<std::uint8_t> code_from_baud(std::uint32_t baud) noexcept {
  for (std::uint8_t c = 0; c < 8; ++c)
    if (baud_from_code(c) == baud) return c;
  return std::nullopt;
}

}  // namespace swarmloc::dxl
