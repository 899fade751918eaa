#include "swarmloc/hal/mock/mock_mcp2221.hpp"

#include <algorithm>
#include <chrono>

#include "swarmloc/hal/mcp2221_i2c.hpp"

namespace swarmloc::hal::mock {

namespace {

constexpr Duration kBusTimeout = std::chrono::milliseconds{10};

// Short reports read as zero-padded, as the chip sees a 64-byte report.
std::uint8_t byte_at(std::span<const std::uint8_t> in, std::size_t i) {
  return i < in.size() ? in[i] : 0;
}

std::uint16_t length_at(std::span<const std::uint8_t> in) {
  return static_cast<std::uint16_t>(byte_at(in, 1) | (byte_at(in, 2) << 8));
}

}  // namespace

std::vector<HidReport> Mcp2221Emulator::respond(std::span<const std::uint8_t> in) {
  if (in.empty()) return {};
  HidReport out(kMcp2221ReportSize, 0);
  out[0] = in[0];
  switch (in[0]) {
    case mcp2221::kStatusSetParameters:
      status_set_parameters(in, out);
      break;
    case mcp2221::kI2cWriteData:
    case mcp2221::kI2cWriteDataNoStop:
      write_data(in, out);
      break;
    case mcp2221::kI2cReadData:
    case mcp2221::kI2cReadDataRepeatedStart:
      read_data(in, out);
      break;
    case mcp2221::kI2cGetData:
      get_data(out);
      break;
    default:
      // Unknown commands are echoed with an error code in byte 1.
      out[1] = 0x01;
      break;
  }
  return {out};
}

void Mcp2221Emulator::status_set_parameters(std::span<const std::uint8_t> in, HidReport& out) {
  if (byte_at(in, 2) == mcp2221::kCancelTransfer) {
    ++cancels_;
    out[2] = state_ != 0 || address_nack_ ? 0x10 : 0x11;
    state_ = 0;
    address_nack_ = false;
    read_pending_ = false;
    held_write_.clear();
    write_buf_.clear();
  }
  if (byte_at(in, 3) == mcp2221::kSetSpeed) {
    if (state_ == 0) {
      divider_ = byte_at(in, 4);
      out[3] = 0x20;
    } else {
      out[3] = 0x21;
    }
  }
  out[8] = state_;
  out[14] = divider_;
  out[20] = address_nack_ ? mcp2221::kStatusAddressNack : 0;
  out[22] = 1;
  out[23] = 1;
}

void Mcp2221Emulator::write_data(std::span<const std::uint8_t> in, HidReport& out) {
  if (write_buf_.empty()) write_lengths_.push_back(length_at(in));
  if (write_buf_.empty() && length_at(in) == 0) {  // no data byte: not a transfer it makes
    out[1] = 0x01;
    out[2] = state_;
    return;
  }
  if (write_buf_.empty()) {
    write_total_ = length_at(in);
    write_addr_ = static_cast<std::uint8_t>(byte_at(in, 3) >> 1);
    write_cmd_ = in[0];
  }
  const std::size_t chunk =
      std::min<std::size_t>(write_total_ - write_buf_.size(), mcp2221::kMaxChunk);
  for (std::size_t i = 0; i < chunk; ++i) write_buf_.push_back(byte_at(in, 4 + i));
  out[1] = 0x00;
  if (write_buf_.size() < write_total_) {
    state_ = 0x42;  // waiting for the next chunk
    return;
  }
  if (write_cmd_ == mcp2221::kI2cWriteDataNoStop) {
    held_write_ = write_buf_;
    held_addr_ = write_addr_;
  } else if (fail_write_state_ != 0) {
    state_ = fail_write_state_;  // stays there until a cancel
    fail_write_state_ = 0;
    write_buf_.clear();
    return;
  } else {
    auto s = bus_.transfer(write_addr_, write_buf_, {}, kBusTimeout, I2cFraming::stop_between);
    const bool nack = !s && s.error().kind == ErrorKind::nack;
    write_buf_.clear();
    if (nack && nack_in_state_only_) {
      state_ = mcp2221::kEngineAddressNack;
      return;
    }
    address_nack_ = nack;
  }
  write_buf_.clear();
  state_ = 0;
}

void Mcp2221Emulator::read_data(std::span<const std::uint8_t> in, HidReport& out) {
  if (busy_reads_ > 0) {
    --busy_reads_;
    out[1] = 0x01;
    out[2] = 0x41;  // still sending the write before it
    return;
  }
  const auto addr = static_cast<std::uint8_t>(byte_at(in, 3) >> 1);
  read_buf_.assign(length_at(in), 0);
  read_pos_ = 0;
  Status s;
  if (in[0] == mcp2221::kI2cReadDataRepeatedStart && !held_write_.empty() && held_addr_ == addr)
    s = bus_.transfer(addr, held_write_, read_buf_, kBusTimeout, I2cFraming::repeated_start);
  else  // a read on its own: START, address+R, data, STOP
    s = bus_.transfer(addr, {}, read_buf_, kBusTimeout, I2cFraming::stop_between);
  held_write_.clear();
  read_nack_ = !s;
  read_pending_ = true;
  out[1] = 0x00;
}

void Mcp2221Emulator::get_data(HidReport& out) {
  auto not_ready = [&] {
    out[1] = 0x41;
    out[3] = 127;
  };
  if (!read_pending_) return not_ready();
  if (read_nack_) {
    out[1] = 0x00;
    out[2] = mcp2221::kEngineAddressNack;
    out[3] = 0;
    address_nack_ = true;
    read_pending_ = false;
    return;
  }
  if (not_ready_ > 0) {
    --not_ready_;
    return not_ready();
  }
  const std::size_t n = std::min(read_buf_.size() - read_pos_, mcp2221::kMaxChunk);
  out[1] = 0x00;
  out[2] = read_pos_ + n >= read_buf_.size() ? mcp2221::kEngineReadComplete
                                             : mcp2221::kEngineReadPartial;
  out[3] = static_cast<std::uint8_t>(n);
  std::copy_n(read_buf_.begin() + static_cast<std::ptrdiff_t>(read_pos_), n, out.begin() + 4);
  read_pos_ += n;
  if (read_pos_ >= read_buf_.size()) read_pending_ = false;
}

std::unique_ptr<MockHidDevice> Mcp2221Emulator::make_device(std::string name) {
  return std::make_unique<MockHidDevice>(
      [this](std::span<const std::uint8_t> r) { return respond(r); }, std::move(name));
}

}  // namespace swarmloc::hal::mock
