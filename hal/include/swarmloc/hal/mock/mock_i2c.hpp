// The mock I2C bus: simulated targets attach by 7-bit address (or decide themselves which
// addresses they answer, like a LIDAR-Lite after an address change); an address nobody
// answers NACKs (as Zephyr's i2c_emul does). Every transfer is logged with its framing, so a
// test can check that a driver never used a repeated START where the device forbids it.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/i2c.hpp"

namespace swarmloc::hal::mock {

// A simulated I2C target as the bus sees it.
class I2cTarget {
 public:
  virtual ~I2cTarget() = default;
  // Whether the target acknowledges `addr7` right now (powered, not locked up, configured).
  [[nodiscard]] virtual bool acknowledges(std::uint8_t addr7) const = 0;
  // The bytes after addr+W. `stop` is true when the master ended the write with STOP, false
  // when a repeated START follows (a read comes next in the same transaction). Returning an
  // error NACKs the data (the bus reports `nack`).
  virtual Status on_write(std::uint8_t addr7, std::span<const std::uint8_t> bytes, bool stop) = 0;
  // Fills `out` after addr+R. `after_repeated_start` tells a target that cannot handle it.
  virtual Status on_read(std::uint8_t addr7, std::span<std::uint8_t> out,
                         bool after_repeated_start) = 0;
};

// One logged transfer.
struct I2cTransaction {
  TimePoint time{};
  std::uint8_t addr7 = 0;
  std::vector<std::uint8_t> written;
  std::vector<std::uint8_t> read;  // what the master received (empty on failure)
  std::size_t read_requested = 0;
  // True when write and read were one transaction joined by a repeated START; false for a
  // STOP between them (or when there was only one phase).
  bool repeated_start = false;
  std::optional<ErrorKind> error;  // nullopt = success
};

// "W 62 [00 04] P" / "W 62 [8f] P R 62 [01 2c] P" / "W 62 [8f] Sr R 62 [00 00] P" / "... NACK".
std::string to_string(const I2cTransaction& t);

// A fault the bus itself injects (before any target sees the transfer).
struct I2cBusFault {
  ErrorKind kind = ErrorKind::nack;
  std::optional<std::uint8_t> addr7;  // only transfers to this address; nullopt = any
  std::size_t skip = 0;               // let this many matching transfers pass first
  std::size_t count = 1;              // then fail this many (SIZE_MAX = forever)
};

class MockI2cBus final : public I2cBus {
 public:
  // `clock` timestamps the log and, with a bus speed set, is advanced by each transfer's
  // wire time (so a ManualClock simulation sees realistic bus time).
  explicit MockI2cBus(Clock& clock, std::string name = "mock");

  Status transfer(std::uint8_t addr7, std::span<const std::uint8_t> write,
                  std::span<std::uint8_t> read, Duration timeout, I2cFraming framing) override;
  [[nodiscard]] std::string describe() const override { return "mock I2C bus '" + name_ + "'"; }

  // A target fixed at one address (the bus checks the address and still asks the target
  // whether it acknowledges, so a powered-off target NACKs).
  void attach(std::uint8_t addr7, I2cTarget& target);
  // A target that decides which addresses it answers.
  void attach(I2cTarget& target);
  void detach(I2cTarget& target);

  // 0 disables wire-time simulation (the default). Wire time = 9 bits per byte incl. the
  // address byte(s), plus START/STOP.
  void set_bus_speed_hz(std::uint32_t hz) { bus_speed_hz_ = hz; }

  void inject(I2cBusFault fault);
  void clear_faults();

  // --- the log ---
  [[nodiscard]] std::vector<I2cTransaction> log() const;
  [[nodiscard]] std::vector<std::string> log_strings() const;
  void clear_log();
  // Logging can be turned off for long benchmark runs (the log otherwise grows forever).
  void set_logging(bool on) { logging_ = on; }
  [[nodiscard]] std::uint64_t transfer_count() const { return transfers_; }

 private:
  struct Attached {
    std::optional<std::uint8_t> addr7;
    I2cTarget* target;
  };
  Result<I2cTarget*> route(std::uint8_t addr7);
  std::optional<ErrorKind> take_fault(std::uint8_t addr7);
  Status do_transfer(std::uint8_t addr7, std::span<const std::uint8_t> write,
                     std::span<std::uint8_t> read, bool repeated_start, I2cTransaction& entry);

  mutable std::mutex mutex_;
  Clock& clock_;
  std::string name_;
  std::vector<Attached> targets_;
  std::deque<I2cBusFault> faults_;
  std::vector<I2cTransaction> log_;
  bool logging_ = true;
  std::uint32_t bus_speed_hz_ = 0;
  std::uint64_t transfers_ = 0;
};

// A register-file target after ArduPilot's SIM_I2CDevice: 256 8-bit registers, a register
// pointer set by the first written byte, further written bytes stored from the pointer on.
// Subclasses map truth to registers in the hooks.
class RegisterFileTarget : public I2cTarget {
 public:
  enum class AutoIncrement : std::uint8_t {
    always,    // every access advances the pointer
    never,     // the pointer stays (reads repeat one register)
    msb_flag,  // bit 7 of the pointer byte requests auto-increment (LIDAR-Lite, many ST parts)
  };

  explicit RegisterFileTarget(std::uint8_t addr7, AutoIncrement mode = AutoIncrement::always);

  [[nodiscard]] bool acknowledges(std::uint8_t addr7) const override { return addr7 == address_; }
  Status on_write(std::uint8_t addr7, std::span<const std::uint8_t> bytes, bool stop) override;
  Status on_read(std::uint8_t addr7, std::span<std::uint8_t> out,
                 bool after_repeated_start) override;

  // --- test / subclass face ---
  [[nodiscard]] std::uint8_t address() const { return address_; }
  void set_address(std::uint8_t addr7) { address_ = addr7; }
  [[nodiscard]] std::uint8_t reg(std::uint8_t r) const { return regs_[r]; }
  void set_reg(std::uint8_t r, std::uint8_t value) { regs_[r] = value; }
  // Registers the master may write; writes elsewhere are ignored and counted.
  void set_writable(std::uint8_t r, bool writable = true) { writable_[r] = writable; }
  [[nodiscard]] std::uint64_t ignored_writes() const { return ignored_writes_; }
  [[nodiscard]] std::uint8_t pointer() const { return pointer_; }

 protected:
  // Called for each register the master writes (after the writable check); the default
  // stores the value. Return an error to NACK the byte.
  virtual Status write_register(std::uint8_t r, std::uint8_t value);
  // Called for each register the master reads; the default returns the stored value.
  virtual std::uint8_t read_register(std::uint8_t r);
  // Called when the pointer byte of a write has been received.
  virtual void on_pointer(std::uint8_t /*pointer_byte*/) {}

 private:
  [[nodiscard]] std::uint8_t resolve(std::uint8_t pointer_byte, bool& increment) const;

  std::uint8_t address_;
  AutoIncrement mode_;
  std::array<std::uint8_t, 256> regs_{};
  std::array<bool, 256> writable_{};
  std::uint8_t pointer_ = 0;
  bool increment_ = false;
  std::uint64_t ignored_writes_ = 0;
};

}  // namespace swarmloc::hal::mock
