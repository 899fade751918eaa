// An MCP2221A emulator for MockHidDevice: answers the HID I2C command set (status/set
// parameters, write, write-no-stop, read, read-repeated-start, get data) by running the
// transfers on an I2cBus behind it (the mock bus with simulated targets). It lets the same
// driver code run over "USB" in tests exactly as it would over a real bridge.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "swarmloc/hal/i2c.hpp"
#include "swarmloc/hal/mock/mock_hid.hpp"

namespace swarmloc::hal::mock {

class Mcp2221Emulator {
 public:
  explicit Mcp2221Emulator(I2cBus& downstream) : bus_(downstream) {}

  // The answer to one output report (always one 64-byte input report).
  std::vector<HidReport> respond(std::span<const std::uint8_t> report);
  // A MockHidDevice wired to this emulator (the emulator must outlive it).
  std::unique_ptr<MockHidDevice> make_device(std::string name = "mock MCP2221");

  // --- test face ---
  // The next `n` Get I2C Data commands answer "not ready yet" (0x41) before the data.
  void delay_read_data(unsigned n) { not_ready_ = n; }
  // A write's address NACK shows in the engine state byte (0x25) only, not in the NACK flag
  // of the status report's byte 20 (the kernel driver checks both; so must the driver).
  void nack_in_state_only(bool on) { nack_in_state_only_ = on; }
  // The next write with STOP ends in this engine state (a time-out: 0x12, 0x23, 0x44, 0x62)
  // instead of reaching the bus; the engine stays there until cancelled.
  void fail_next_write(std::uint8_t state) { fail_write_state_ = state; }
  // The next `n` read requests are refused as busy (byte 1 0x01, engine state 0x41), as the
  // chip does while it still finishes the transfer before.
  void busy_read_requests(unsigned n) { busy_reads_ = n; }
  // The length field of every I2C write command received (0x90 / 0x94), in order. The chip
  // takes 1..65535: a zero-length write is refused (byte 1 0x01) and counted here too.
  [[nodiscard]] const std::vector<std::uint16_t>& write_lengths() const { return write_lengths_; }
  [[nodiscard]] std::uint8_t divider() const { return divider_; }
  [[nodiscard]] unsigned cancels() const { return cancels_; }

 private:
  // One handler per HID command (MCP2221A datasheet, "Command Set"); each fills `out`.
  void status_set_parameters(std::span<const std::uint8_t> in, HidReport& out);
  void write_data(std::span<const std::uint8_t> in, HidReport& out);  // 0x90 / 0x94
  void read_data(std::span<const std::uint8_t> in, HidReport& out);   // 0x91 / 0x93
  void get_data(HidReport& out);                                      // 0x40

  I2cBus& bus_;
  std::uint8_t divider_ = 117;  // 100 kHz after power-up
  std::uint8_t state_ = 0;      // I2C engine state (0 idle)
  bool address_nack_ = false;
  std::uint16_t write_total_ = 0;
  std::uint8_t write_addr_ = 0;
  std::uint8_t write_cmd_ = 0;
  std::vector<std::uint8_t> write_buf_;
  std::vector<std::uint8_t> held_write_;  // from a write-no-stop, for a repeated-start read
  std::uint8_t held_addr_ = 0;
  std::vector<std::uint8_t> read_buf_;
  std::size_t read_pos_ = 0;
  bool read_nack_ = false;
  bool read_pending_ = false;
  unsigned not_ready_ = 0;
  unsigned cancels_ = 0;
  bool nack_in_state_only_ = false;
  std::uint8_t fail_write_state_ = 0;
  unsigned busy_reads_ = 0;
  std::vector<std::uint16_t> write_lengths_;
};

}  // namespace swarmloc::hal::mock
