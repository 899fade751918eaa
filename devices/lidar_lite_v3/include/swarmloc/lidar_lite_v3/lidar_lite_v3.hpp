// Garmin LIDAR-Lite v3 driver over any I2cBus (i2c-dev, MCP2221 via hidapi, the mock bus
// with the simulator): probe, reset, presets, single-shot acquisition with the manufacturer's
// bias-correction schedule, STATUS decoding, address change by serial number, and recovery
// by power-cycling through POWER_EN.
//
// Bus discipline (Operation Manual, "I2C Protocol Operation", p. 6; Garmin LLv3 I2C
// guidelines): a register write is one [reg, value] burst; a register read is a pointer
// write, STOP, then a separate read — never a repeated START. The driver's hal::I2cDevice is
// bound to STOP-between framing once, so no call site can choose otherwise.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/gpio.hpp"
#include "swarmloc/hal/i2c.hpp"
#include "swarmloc/hal/result.hpp"
#include "swarmloc/lidar_lite_v3/registers.hpp"

namespace swarmloc::lidar {

using hal::Duration;
using hal::Result;
using hal::Status;
using hal::TimePoint;

// STATUS (0x01) decoded.
struct DeviceStatus {
  std::uint8_t raw = 0;
  [[nodiscard]] bool busy() const { return (raw & reg::kStatusBusy) != 0; }
  [[nodiscard]] bool reference_overflow() const {
    return (raw & reg::kStatusReferenceOverflow) != 0;
  }
  [[nodiscard]] bool signal_overflow() const { return (raw & reg::kStatusSignalOverflow) != 0; }
  [[nodiscard]] bool invalid_signal() const { return (raw & reg::kStatusInvalidSignal) != 0; }
  [[nodiscard]] bool secondary_return() const { return (raw & reg::kStatusSecondaryReturn) != 0; }
  [[nodiscard]] bool healthy() const { return (raw & reg::kStatusHealth) != 0; }
  [[nodiscard]] bool process_error() const { return (raw & reg::kStatusProcessError) != 0; }
  // "busy healthy signal-overflow" — the flags that are set, for logs.
  [[nodiscard]] std::string describe() const;
};

// The configuration presets of the operating manual / Garmin's Arduino library configure().
enum class Preset : std::uint8_t {
  balanced,                    // 0: default, balanced performance
  short_range_high_speed,      // 1: max acquisition count 0x1d
  default_range_higher_speed,  // 2: quick termination on
  maximum_range,               // 3: max acquisition count 0xff
  high_sensitivity,            // 4: threshold bypass 0x80, more erroneous readings
  low_sensitivity,             // 5: threshold bypass 0xb0, fewer erroneous readings
};

struct PresetRegisters {
  std::uint8_t sig_count_val;     // 0x02
  std::uint8_t acq_config;        // 0x04
  std::uint8_t threshold_bypass;  // 0x1c
};

[[nodiscard]] PresetRegisters preset_registers(Preset p) noexcept;
[[nodiscard]] std::string_view to_string(Preset p) noexcept;
[[nodiscard]] std::span<const Preset> all_presets() noexcept;
// Accepts the names of to_string ("balanced", "short-range-high-speed", ...) and 0..5.
[[nodiscard]] Result<Preset> parse_preset(std::string_view name);

enum class InvalidReason : std::uint8_t {
  none,
  invalid_signal,       // STATUS bit 3: no correlation peak found
  weak_return,          // the device reported <= 1 cm: its "no return" value
  low_signal_strength,  // SIGNAL_STRENGTH under the configured threshold
  process_error,        // STATUS bit 6: system error during the measurement
  unhealthy,            // STATUS bit 5 clear: reference or receiver bias not operational
};
[[nodiscard]] std::string_view to_string(InvalidReason r) noexcept;

struct Measurement {
  TimePoint time{};  // when STATUS reported the acquisition finished
  std::uint16_t distance_cm = 0;
  bool valid = false;
  InvalidReason reason = InvalidReason::none;
  std::uint8_t signal_strength = 0;
  bool bias_corrected = false;
  DeviceStatus status{};
};

struct ProbeInfo {
  std::uint8_t address = reg::kDefaultAddress;
  std::uint16_t unit_id = 0;  // serial number (UNIT_ID_HIGH/LOW)
  DeviceStatus status{};
  std::uint8_t hardware_version = 0;
  std::uint8_t software_version = 0;
};

struct RecoveryEvent {
  enum class Kind : std::uint8_t { power_cycle, reset };
  TimePoint time{};
  Kind kind = Kind::power_cycle;
  std::string cause;  // the error that triggered it
  bool succeeded = false;
  std::string detail;  // why re-initialisation failed, when it did
};
[[nodiscard]] std::string_view to_string(RecoveryEvent::Kind k) noexcept;

struct LidarConfig {
  // The address the unit should answer. A non-default address is (re)programmed through
  // the serial-number procedure at initialize() and after every power cycle, because the
  // LIDAR-Lite forgets it on power loss or reset.
  std::uint8_t address = reg::kDefaultAddress;
  bool disable_default_address = true;  // with a non-default address: stop answering 0x62
  Preset preset = Preset::balanced;
  std::optional<std::uint8_t> threshold_bypass;  // raw 0x1c override (manual: 0x20..0x60 work well)
  unsigned bias_correction_period = 100;  // manufacturer: correct once every 100 measurements
  std::uint8_t min_signal_strength = 0;   // 0 = do not judge by signal strength
  Duration io_timeout = std::chrono::milliseconds{10};
  // Longest acquisition (maximum-range preset, weak target) is a few ms; KDRV budgets ~20 ms.
  Duration busy_timeout = std::chrono::milliseconds{30};
  Duration busy_poll_interval = std::chrono::microseconds{100};
  Duration startup_time = std::chrono::milliseconds{22};    // "re-initialization takes ~22 ms"
  Duration power_off_time = std::chrono::milliseconds{20};  // hold POWER_EN low this long
  unsigned failures_before_recovery = 3;  // consecutive failures that trigger a recovery
  // Extra attempts for a failed register read (reads are idempotent until the next
  // acquisition command, so a retried read never returns an older measurement).
  unsigned read_retries = 2;
  // Sleep most of the previous acquisition's busy time before the first STATUS poll, so a
  // measurement costs a couple of polls instead of dozens (less bus traffic, less timer
  // overshoot on a real clock). The estimate re-learns itself every measurement.
  bool adaptive_first_poll = true;
};

// Checks a config: names the offending field.
[[nodiscard]] Status validate(const LidarConfig& config);

struct LidarStats {
  std::uint64_t measurements = 0;      // acquisitions that returned a Measurement
  std::uint64_t invalid = 0;           // of those, marked invalid
  std::uint64_t bias_corrections = 0;  // acquisitions with receiver bias correction
  std::uint64_t failures = 0;          // measure() calls that returned an error
  std::uint64_t consecutive_failures = 0;
  std::uint64_t recoveries = 0;  // recovery attempts (power cycles or resets)
};

class LidarLiteV3 {
 public:
  // `power_enable` (optional) drives POWER_EN: active = powered. Without it recovery falls
  // back to a reset command, which a locked-up unit will not hear.
  LidarLiteV3(hal::I2cBus& bus, hal::Clock& clock, LidarConfig config = {},
              hal::GpioLine* power_enable = nullptr);

  // Reads STATUS, the serial number and the version registers at the current address.
  Result<ProbeInfo> probe();
  // Powers the unit (if a POWER_EN line is given), waits the start-up time, moves it to the
  // configured address and applies the preset.
  Status initialize();
  // ACQ_COMMAND <- 0x00: every register, including the address, returns to its default;
  // waits the start-up time and re-applies the configuration.
  Status reset();
  Status apply_preset(Preset p);
  Status set_threshold_bypass(std::uint8_t value);
  // The serial-number procedure (manual "changing the I2C address"): read UNIT_ID, write it
  // to I2C_ID_HIGH/LOW, write the new address to I2C_SEC_ADDR, enable it through I2C_CONFIG
  // at the current address, optionally disable 0x62 through the new address. Volatile.
  Status change_address(std::uint8_t new_addr7, bool disable_default = true);

  // One acquisition, bias-corrected on the manufacturer's schedule.
  Result<Measurement> measure();
  Result<Measurement> measure(bool bias_correction);

  Result<DeviceStatus> read_status();
  Result<std::uint16_t> read_unit_id();
  Result<std::uint8_t> read_signal_strength();
  Result<std::int8_t> read_velocity_cm();  // current minus previous distance
  Result<std::uint8_t> read_register(std::uint8_t r);
  Status write_register(std::uint8_t r, std::uint8_t value);

  // Power-cycles through POWER_EN and re-applies the configuration (counted as a recovery).
  Status power_cycle(std::string cause = "requested");

  [[nodiscard]] std::uint8_t address() const;
  [[nodiscard]] const LidarConfig& config() const { return config_; }
  [[nodiscard]] LidarStats stats() const;
  [[nodiscard]] std::vector<RecoveryEvent> recoveries() const;
  // Called for every recovery, after the driver has released its lock (so the listener may
  // call back into the driver: stats(), recoveries()); the CLI logs it.
  void set_recovery_listener(std::function<void(const RecoveryEvent&)> listener);

 private:
  // A high/low register pair read in one auto-incremented transfer (high byte first).
  Result<std::array<std::uint8_t, 2>> read_pair(std::uint8_t high_reg);
  // SIG_COUNT_VAL, ACQ_CONFIG_REG, THRESHOLD_BYPASS in the order of Garmin's configure().
  Status write_preset(Preset p, std::optional<std::uint8_t> threshold_bypass);
  Status wait_until_ready(DeviceStatus& status, TimePoint& ready_at, TimePoint first_poll);
  Status apply_configuration();
  Status change_address_locked(std::uint8_t new_addr7, bool disable_default);
  Result<Measurement> acquire(bool bias_correction);
  // Measures under the lock, then hands a recovery it caused to the listener unlocked.
  Result<Measurement> measure_then_notify(std::optional<bool> bias_correction);
  // nullopt: the manufacturer's schedule decides, under the same lock as the acquisition.
  Result<Measurement> measure_locked(std::optional<bool> bias_correction,
                                     std::optional<RecoveryEvent>& recovery);
  void record_failure(const hal::Error& error, std::optional<RecoveryEvent>& recovery);
  RecoveryEvent recover(const std::string& cause);
  // Hands a recovery to the listener; called with mutex_ released.
  void notify(const std::optional<RecoveryEvent>& recovery);

  mutable std::mutex mutex_;  // held across whole register operations (Garmin: split writes)
  hal::Clock& clock_;
  LidarConfig config_;
  hal::GpioLine* power_;
  hal::I2cDevice dev_;             // the unit's current address, STOP-between framing, io_timeout
  unsigned since_correction_ = 0;  // 0 = the next scheduled acquisition is corrected
  std::array<Duration, 2> learned_busy_{};  // busy time estimate without / with bias correction
  unsigned polls_ = 0;                      // STATUS reads of the current acquisition
  LidarStats stats_;
  std::vector<RecoveryEvent> recoveries_;
  std::function<void(const RecoveryEvent&)> listener_;
};

}  // namespace swarmloc::lidar
