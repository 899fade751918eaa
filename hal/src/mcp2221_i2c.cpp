#include "swarmloc/hal/mcp2221_i2c.hpp"

#include <algorithm>
#include <fstream>
#include <system_error>

#include "swarmloc/hal/hex.hpp"

namespace swarmloc::hal {

namespace {

constexpr std::uint8_t addr_write(std::uint8_t addr7) {
  return static_cast<std::uint8_t>(addr7 << 1);
}
// The datasheet asks for the read bit set in the address byte of read commands.
constexpr std::uint8_t addr_read(std::uint8_t addr7) {
  return static_cast<std::uint8_t>((addr7 << 1) | 1U);
}

// The chip needs a moment between a command and polling its result (the kernel driver
// sleeps ~1 ms after each write chunk; polls are cheap).
constexpr Duration kPollInterval = std::chrono::microseconds{200};
// A read request refused while the engine finishes the previous transfer is offered again after
// this long (Linux hid-mcp2221 returns EAGAIN and the I2C core retries the transfer).
constexpr Duration kBusyRetry = std::chrono::milliseconds{1};

// What an engine state byte says went wrong, or "" when it is no failure (idle, or still busy).
// 0x25 is an address NACK, the four time-outs are the engine's own (hid-mcp2221 maps the same
// bytes to ENXIO and ETIMEDOUT).
const char* engine_failure(std::uint8_t state) {
  switch (state) {
    case mcp2221::kEngineAddressNack:
      return "address NACK";
    case mcp2221::kEngineStartTimeout:
      return "START timeout";
    case mcp2221::kEngineAddressTimeout:
      return "address timeout";
    case mcp2221::kEngineDataTimeout:
      return "data timeout";
    case mcp2221::kEngineStopTimeout:
      return "STOP timeout";
    default:
      return "";
  }
}

}  // namespace

Mcp2221I2c::Mcp2221I2c(std::unique_ptr<HidDevice> device, Clock& clock, std::string label)
    : device_(std::move(device)), clock_(clock), label_(std::move(label)) {}

std::string Mcp2221I2c::describe() const {
  return "MCP2221 " + (label_.empty() ? device_->describe() : label_);
}

Result<std::uint8_t> Mcp2221I2c::speed_divider(std::uint32_t hz) {
  // The divider is one byte; the kernel driver clamps the bus to 50..400 kHz.
  if (hz < 50'000 || hz > 400'000)
    return make_error(ErrorKind::invalid_argument, "MCP2221 I2C speed " + std::to_string(hz) +
                                                       " Hz is outside 50000..400000 Hz");
  return static_cast<std::uint8_t>(mcp2221::kClockHz / hz - 3);
}

std::array<std::uint8_t, kMcp2221ReportSize> Mcp2221I2c::write_report(
    std::uint8_t command, std::uint8_t addr7, std::uint16_t total_length,
    std::span<const std::uint8_t> chunk) {
  Report r{};
  r[0] = command;
  r[1] = static_cast<std::uint8_t>(total_length & 0xff);
  r[2] = static_cast<std::uint8_t>(total_length >> 8);
  r[3] = addr_write(addr7);
  std::copy_n(chunk.begin(), std::min(chunk.size(), mcp2221::kMaxChunk), r.begin() + 4);
  return r;
}

std::array<std::uint8_t, kMcp2221ReportSize> Mcp2221I2c::read_report(std::uint8_t command,
                                                                     std::uint8_t addr7,
                                                                     std::uint16_t length) {
  Report r{};
  r[0] = command;
  r[1] = static_cast<std::uint8_t>(length & 0xff);
  r[2] = static_cast<std::uint8_t>(length >> 8);
  r[3] = addr_read(addr7);
  return r;
}

Result<Mcp2221I2c::Report> Mcp2221I2c::command(const Report& out, TimePoint deadline) {
  SWARMLOC_TRY(device_->write(out));
  Report in{};
  for (;;) {
    const Duration left = std::max(deadline - clock_.now(), Duration{std::chrono::milliseconds{1}});
    auto n = device_->read(in, left);
    // The context is formatted only on the error path (a command runs per transfer).
    if (!n)
      return std::move(n).error().with_context(describe() + ": no answer to command " +
                                               hex_byte(out[0]));
    // A reply to an earlier, timed-out command may still be queued: skip it.
    if (*n >= 1 && in[0] == out[0]) return in;
    if (clock_.now() >= deadline)
      return make_error(ErrorKind::protocol, describe() + ": answers to command " +
                                                 hex_byte(out[0]) + " echo " + hex_byte(in[0]) +
                                                 " instead");
  }
}

Result<Mcp2221Status> Mcp2221I2c::status() {
  Report out{};
  out[0] = mcp2221::kStatusSetParameters;
  SWARMLOC_TRY_ASSIGN(const Report in, command(out, clock_.now() + std::chrono::milliseconds{50}));
  Mcp2221Status s;
  s.cancel_result = in[2];
  s.speed_result = in[3];
  s.i2c_state = in[8];
  s.requested_length = static_cast<std::uint16_t>(in[9] | (in[10] << 8));
  s.transferred_length = static_cast<std::uint16_t>(in[11] | (in[12] << 8));
  s.divider = in[14];
  s.address = static_cast<std::uint16_t>(in[16] | (in[17] << 8));
  s.address_nack = (in[20] & mcp2221::kStatusAddressNack) != 0;
  s.scl_high = in[22] != 0;
  s.sda_high = in[23] != 0;
  return s;
}

Status Mcp2221I2c::cancel() {
  Report out{};
  out[0] = mcp2221::kStatusSetParameters;
  out[2] = mcp2221::kCancelTransfer;
  SWARMLOC_TRY(command(out, clock_.now() + std::chrono::milliseconds{50}));
  // "a few hundreds of microseconds" until the bus is released
  clock_.sleep_for(std::chrono::microseconds{500});
  return {};
}

void Mcp2221I2c::cancel_quietly() {
  (void)cancel();
}

Status Mcp2221I2c::set_speed_hz(std::uint32_t hz) {
  SWARMLOC_TRY_ASSIGN(const auto div, speed_divider(hz));
  Report out{};
  out[0] = mcp2221::kStatusSetParameters;
  out[3] = mcp2221::kSetSpeed;
  out[4] = div;
  SWARMLOC_TRY_ASSIGN(const Report in, command(out, clock_.now() + std::chrono::milliseconds{50}));
  if (in[3] != mcp2221::kSpeedAccepted)
    return make_error(ErrorKind::busy,
                      describe() + ": speed not set (a transfer is in progress; cancel it first)");
  return {};
}

Status Mcp2221I2c::engine_error(std::uint8_t state, std::uint8_t addr7, const char* what) {
  cancel_quietly();
  if (state == mcp2221::kEngineAddressNack)
    return make_error(ErrorKind::nack,
                      describe() + ": address " + hex_byte(addr7) + " not acknowledged");
  return make_error(ErrorKind::timeout, describe() + ": " + what + " " + hex_byte(addr7) +
                                            ": the I2C engine reports a " + engine_failure(state) +
                                            " (state " + hex_byte(state) + ")");
}

Status Mcp2221I2c::wait_write_done(std::uint8_t addr7, TimePoint deadline) {
  for (;;) {
    SWARMLOC_TRY_ASSIGN(const Mcp2221Status s, status());
    // The NACK flag (byte 20) or the engine state byte: firmware sets either, and a failed
    // transfer leaves the engine in its failure state instead of returning to idle, so
    // waiting for idle would wait out the deadline and report a timeout for a NACK.
    if (s.address_nack) return engine_error(mcp2221::kEngineAddressNack, addr7, "write to");
    if (*engine_failure(s.i2c_state)) return engine_error(s.i2c_state, addr7, "write to");
    if (s.i2c_state == 0) return {};
    if (clock_.now() >= deadline) {
      cancel_quietly();
      return make_error(ErrorKind::timeout, describe() + ": write to " + hex_byte(addr7) +
                                                " not finished before the deadline (engine state " +
                                                hex_byte(s.i2c_state) + ", SCL " +
                                                (s.scl_high ? "high" : "LOW") + ", SDA " +
                                                (s.sda_high ? "high" : "LOW") + ")");
    }
    clock_.sleep_for(kPollInterval);
  }
}

Status Mcp2221I2c::write_phase(std::uint8_t cmd, std::uint8_t addr7,
                               std::span<const std::uint8_t> data, TimePoint deadline) {
  if (data.size() > 0xffff)
    return make_error(ErrorKind::invalid_argument, describe() + ": write longer than 65535 bytes");
  std::size_t sent = 0;
  do {
    const std::size_t len = std::min(data.size() - sent, mcp2221::kMaxChunk);
    const Report out =
        write_report(cmd, addr7, static_cast<std::uint16_t>(data.size()), data.subspan(sent, len));
    for (;;) {
      SWARMLOC_TRY_ASSIGN(const Report in, command(out, deadline));
      if (in[1] == 0x00) break;
      // Refused: byte 2 is the engine state; a failure state ends the transfer at once.
      if (*engine_failure(in[2])) return engine_error(in[2], addr7, "write to");
      // 0x01: the engine is still sending the previous chunk; offer this one again.
      if (clock_.now() >= deadline) {
        cancel_quietly();
        return make_error(ErrorKind::busy, describe() + ": I2C engine busy, write to " +
                                               hex_byte(addr7) + " refused");
      }
      clock_.sleep_for(kPollInterval);
    }
    sent += len;
  } while (sent < data.size());
  // A write with STOP must have finished (and been acknowledged) before the next command;
  // after a write without STOP the engine waits for the repeated-START read instead.
  if (cmd == mcp2221::kI2cWriteData) SWARMLOC_TRY(wait_write_done(addr7, deadline));
  return {};
}

Status Mcp2221I2c::read_phase(std::uint8_t cmd, std::uint8_t addr7, std::span<std::uint8_t> out,
                              TimePoint deadline) {
  if (out.size() > 0xffff)
    return make_error(ErrorKind::invalid_argument, describe() + ": read longer than 65535 bytes");
  const Report request = read_report(cmd, addr7, static_cast<std::uint16_t>(out.size()));
  for (;;) {
    SWARMLOC_TRY_ASSIGN(const Report started, command(request, deadline));
    if (started[1] == 0x00) break;
    if (*engine_failure(started[2])) return engine_error(started[2], addr7, "read from");
    // Still finishing the write before it (the repeated-START read follows a write without
    // STOP at once): offer the request again a moment later, as the kernel's retry does.
    if (clock_.now() >= deadline) {
      cancel_quietly();
      return make_error(ErrorKind::busy, describe() + ": I2C engine busy, read from " +
                                             hex_byte(addr7) + " refused until the deadline");
    }
    clock_.sleep_for(kBusyRetry);
  }
  std::size_t got = 0;
  Report get{};
  get[0] = mcp2221::kI2cGetData;
  while (got < out.size()) {
    SWARMLOC_TRY_ASSIGN(const Report in, command(get, deadline));
    if (*engine_failure(in[2])) return engine_error(in[2], addr7, "read from");
    // A report that claims data but carries none (length byte 0) is "not there yet" too:
    // taking it as progress let a chip stuck answering 0x55/0 bytes spin this loop forever,
    // past the deadline (found by fuzz/fuzz_mcp2221.cpp).
    const bool data_ready =
        in[1] == 0x00 && in[3] != 127 && in[3] != 0 &&
        (in[2] == mcp2221::kEngineReadComplete || in[2] == mcp2221::kEngineReadPartial);
    if (data_ready) {
      const std::size_t n = std::min<std::size_t>({in[3], out.size() - got, mcp2221::kMaxChunk});
      std::copy_n(in.begin() + 4, n, out.begin() + static_cast<std::ptrdiff_t>(got));
      got += n;
      continue;
    }
    // 0x41 / 127: the data is not there yet.
    if (clock_.now() >= deadline) {
      cancel_quietly();
      return make_error(ErrorKind::timeout, describe() + ": read from " + hex_byte(addr7) +
                                                " returned " + std::to_string(got) + " of " +
                                                std::to_string(out.size()) +
                                                " bytes before the deadline");
    }
    clock_.sleep_for(kPollInterval);
  }
  return {};
}

Status Mcp2221I2c::transfer(std::uint8_t addr7, std::span<const std::uint8_t> write,
                            std::span<std::uint8_t> read, Duration timeout, I2cFraming framing) {
  if (addr7 > 0x7f)
    return make_error(ErrorKind::invalid_argument,
                      "I2C address " + hex_byte(addr7) + " is not 7-bit");
  const TimePoint deadline = clock_.now() + timeout;
  Status s;
  const bool combined = framing == I2cFraming::repeated_start && !write.empty() && !read.empty();
  if (write.empty() && read.empty()) {
    // An address probe. The chip's write and read commands carry at least one data byte
    // (datasheet, I2C Write Data: length 1..65535), so the probe reads one byte and drops it:
    // the address phase is the same, and a read moves no register (a written byte would be
    // taken as a register pointer).
    std::array<std::uint8_t, 1> dummy{};
    return read_phase(mcp2221::kI2cReadData, addr7, dummy, deadline);
  }
  if (!write.empty())
    s = write_phase(combined ? mcp2221::kI2cWriteDataNoStop : mcp2221::kI2cWriteData, addr7, write,
                    deadline);
  if (s && !read.empty())
    s = read_phase(combined ? mcp2221::kI2cReadDataRepeatedStart : mcp2221::kI2cReadData, addr7,
                   read, deadline);
  if (!s) std::fill(read.begin(), read.end(), std::uint8_t{0});
  return s;
}

// ---- discovery -------------------------------------------------------------------------

std::vector<Mcp2221KernelBinding> find_mcp2221_kernel_bindings(
    const std::filesystem::path& sysfs_root) {
  namespace fs = std::filesystem;
  std::vector<Mcp2221KernelBinding> out;
  std::error_code ec;
  const fs::path driver = sysfs_root / "bus/hid/drivers/mcp2221";
  if (!fs::is_directory(driver, ec)) return out;
  // i2c adapters the driver registered, by name.
  std::vector<std::string> adapters;
  const fs::path i2c = sysfs_root / "bus/i2c/devices";
  if (fs::is_directory(i2c, ec)) {
    for (const auto& e : fs::directory_iterator(i2c, ec)) {
      std::ifstream nf(e.path() / "name");
      std::string name;
      std::getline(nf, name);
      if (name.find("MCP2221") != std::string::npos)
        adapters.push_back("/dev/" + e.path().filename().string());
    }
  }
  std::sort(adapters.begin(), adapters.end());
  for (const auto& e : fs::directory_iterator(driver, ec)) {
    const std::string id = e.path().filename().string();
    // Bound devices appear as "BUS:VID:PID.N" links; the rest are bind/unbind/uevent/module.
    if (id.find(':') == std::string::npos) continue;
    Mcp2221KernelBinding b;
    b.hid_id = id;
    b.i2c_devices = adapters;
    out.push_back(std::move(b));
  }
  std::sort(out.begin(), out.end(),
            [](const auto& a, const auto& b) { return a.hid_id < b.hid_id; });
  return out;
}

std::string explain_mcp2221_kernel_bindings(const std::vector<Mcp2221KernelBinding>& bindings) {
  if (bindings.empty()) return {};
  std::string s = "the kernel driver hid-mcp2221 owns ";
  for (std::size_t i = 0; i < bindings.size(); ++i) s += (i ? ", " : "") + bindings[i].hid_id;
  s += " and hides its hidraw node. Either use it through i2c-dev";
  if (!bindings.front().i2c_devices.empty()) {
    s += " (";
    for (std::size_t i = 0; i < bindings.front().i2c_devices.size(); ++i)
      s += (i ? " or " : "") + ("--bus " + bindings.front().i2c_devices[i]);
    s += ")";
  } else {
    s += " (--bus /dev/i2c-N, see i2cdetect -l)";
  }
  s += ", or release it for hidapi: echo " + bindings.front().hid_id +
       " | sudo tee /sys/bus/hid/drivers/mcp2221/unbind (add 'blacklist hid_mcp2221' to "
       "/etc/modprobe.d/ to keep it released after re-plugging)";
  return s;
}

Result<std::unique_ptr<Mcp2221I2c>> open_mcp2221(HidEnumerator& hid, Clock& clock,
                                                 std::string_view serial,
                                                 const std::filesystem::path& sysfs_root) {
  SWARMLOC_TRY_ASSIGN(const auto list, hid.list(kMcp2221Vid, kMcp2221Pid));
  std::vector<HidDeviceInfo> match;
  for (const auto& d : list)
    if (serial.empty() || d.serial == serial) match.push_back(d);
  // The MCP2221 exposes its HID interface as interface 2 (0 and 1 are the CDC serial port).
  if (match.size() > 1) {
    std::vector<HidDeviceInfo> iface2;
    for (const auto& d : match)
      if (d.interface_number == 2 || d.interface_number < 0) iface2.push_back(d);
    if (!iface2.empty()) match = iface2;
  }
  if (match.empty()) {
    std::string msg = "no MCP2221 (USB 04d8:00dd)";
    if (!serial.empty()) msg += " with serial '" + std::string(serial) + "'";
    msg += " found through hidapi";
    const auto bound = find_mcp2221_kernel_bindings(sysfs_root);
    if (!bound.empty())
      msg += ": " + explain_mcp2221_kernel_bindings(bound);
    else if (!list.empty())
      msg += " (" + std::to_string(list.size()) + " present with other serials)";
    return make_error(ErrorKind::not_found, msg);
  }
  if (match.size() > 1) {
    std::string msg = "several MCP2221s found, name one by serial:";
    for (const auto& d : match) msg += " '" + d.serial + "'";
    return make_error(ErrorKind::invalid_argument, msg);
  }
  SWARMLOC_TRY_ASSIGN(auto dev, hid.open(match.front()));
  const std::string label =
      match.front().serial.empty() ? match.front().path : "SN " + match.front().serial;
  return std::make_unique<Mcp2221I2c>(std::move(dev), clock, label);
}

}  // namespace swarmloc::hal
