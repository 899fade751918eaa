// Packet-level model of an XL430-W250-T: the same control table, EEPROM lock, Status Return
// Level, Return Delay Time, position dynamics with profile velocity/acceleration and a
// P-controller, hardware-error shutdown, and fault injection on its replies.
//
// Two faces (the emulator sits beside its driver): the bus face (`handle`, used by
// SimBus) and the test face below it. The model knows nothing of any world: a world simulator
// drives it through step()/set_present_load() and reads present_position_steps().
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <span>
#include <vector>

#include "swarmloc/dynamixel/control_table.hpp"
#include "swarmloc/dynamixel/protocol.hpp"
#include "swarmloc/hal/clock.hpp"

namespace swarmloc::dxl::sim {

enum class FaultKind : std::uint8_t {
  drop,            // the next reply is not sent
  corrupt,         // one byte of the next reply is flipped (CRC fails)
  corrupt_length,  // the LEN field of the next reply is damaged (high byte set)
  garbage,         // junk bytes (including a false header) precede the next reply
  late,            // the next reply is sent `delay` later than it should be
};

struct Fault {
  FaultKind kind = FaultKind::drop;
  int count = 1;          // how many consecutive replies it affects
  hal::Duration delay{};  // for `late`
};

// A status packet the servo sends, with the time it waits before sending it.
struct SimReply {
  std::vector<std::uint8_t> bytes;
  hal::Duration delay{};  // Return Delay Time plus any injected lateness
};

class SimXl430 {
 public:
  explicit SimXl430(std::uint8_t id = 1, std::uint8_t firmware = 46);

  // ---- bus face ----------------------------------------------------------------------
  [[nodiscard]] std::uint8_t id() const;
  [[nodiscard]] std::uint32_t baud() const;  // from Baud Rate (8)
  [[nodiscard]] hal::Duration return_delay() const;
  [[nodiscard]] bool responsive(hal::TimePoint t) const;  // false while rebooting
  // Advances the dynamics to `t` (the first call only sets the time base).
  void advance_to(hal::TimePoint t);
  // Executes one instruction addressed to this servo (or broadcast) received at `t`.
  // Returns the status packet to send, if any (after Status Return Level and faults).
  std::optional<SimReply> handle(Instruction ins, bool broadcast,
                                 std::span<const std::uint8_t> params, hal::TimePoint t);
  // Status packet for one item of a Sync/Bulk Read.
  std::optional<SimReply> handle_group_read(std::uint16_t address, std::uint16_t length,
                                            hal::TimePoint t);
  // One slot (ERR ID DATA) of a Fast Sync Read; nullopt if it stays silent.
  std::optional<std::vector<std::uint8_t>> fast_slot(std::uint16_t address, std::uint16_t length,
                                                     hal::TimePoint t);
  // Applies one item of a Sync/Bulk Write (never answered).
  void apply_group_write(std::uint16_t address, std::span<const std::uint8_t> data);

  // ---- test face ---------------------------------------------------------------------
  void step(hal::Duration dt);
  void inject(Fault f);
  // Sets Hardware Error Status bits (hw_error::*); bits also in Shutdown (63) turn torque off.
  void inject_hardware_error(std::uint8_t bits);
  void set_present_load(std::int16_t load_per_mille);
  void set_present_temperature(std::uint8_t deg_c);
  void set_present_input_voltage(std::uint16_t decivolts);
  // Moves the shaft (e.g. an external torque); the encoder reads it at once.
  void set_present_position_steps(std::int32_t steps);
  [[nodiscard]] std::int32_t present_position_steps() const;
  [[nodiscard]] double present_velocity_steps_per_s() const;
  [[nodiscard]] bool torque_on() const;
  // Raw control-table access that bypasses every check (test setup).
  [[nodiscard]] std::uint32_t peek(std::uint16_t address, std::uint8_t size) const;
  void poke(std::uint16_t address, std::uint8_t size, std::uint32_t value);
  // Power cycle: RAM back to defaults, hardware error cleared, shaft where it is.
  void power_cycle();
  void set_boot_time(hal::Duration d);
  [[nodiscard]] std::uint64_t instructions_handled() const;

 private:
  using Lock = std::lock_guard<std::mutex>;
  void reset_ram();
  void reset_eeprom(bool keep_id, bool keep_baud);
  void sync_present();
  void step_locked(double dt_s);
  std::uint32_t get(const Register& r) const;
  std::int64_t get_signed(const Register& r) const;
  void put(const Register& r, std::int64_t v);
  // Validates and applies a write of `data` at `address`; returns the error number.
  ServoError write_locked(std::uint16_t address, std::span<const std::uint8_t> data, bool apply);
  void after_write(std::uint16_t address, std::size_t length);
  // Replies come from the ID the instruction was addressed to (`reply_id_`), even when the
  // instruction changed the ID.
  std::optional<SimReply> reply_locked(ServoError err, std::span<const std::uint8_t> params,
                                       bool is_read_or_ping, bool is_ping);
  std::vector<std::uint8_t> read_locked(std::uint16_t address, std::uint16_t length) const;
  // handle()'s Read, Factory Reset and Clear instructions.
  std::optional<SimReply> read_instruction_locked(std::span<const std::uint8_t> p);
  std::optional<SimReply> factory_reset_locked(bool broadcast, std::span<const std::uint8_t> p,
                                               hal::TimePoint t);
  std::optional<SimReply> clear_locked(std::span<const std::uint8_t> p);
  std::uint8_t error_byte(ServoError e) const;
  void apply_faults(SimReply& r);

  mutable std::mutex mutex_;
  std::array<std::uint8_t, kControlTableSize> table_{};
  std::uint8_t firmware_;
  double position_ = 2048.0;  // steps, continuous
  double velocity_ = 0.0;     // steps/s
  std::optional<hal::TimePoint> last_time_;
  hal::TimePoint boot_until_{};
  hal::Duration boot_time_{std::chrono::milliseconds(50)};
  std::optional<std::pair<std::uint16_t, std::vector<std::uint8_t>>> registered_;
  std::deque<Fault> faults_;
  std::uint64_t handled_ = 0;
  std::uint8_t reply_id_ = 1;
  double time_ms_ = 0;  // for Realtime Tick
};

}  // namespace swarmloc::dxl::sim
