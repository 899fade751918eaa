#include "swarmloc/lidar_lite_v3/lidar_lite_v3.hpp"

#include <array>
#include <charconv>

#include "swarmloc/hal/hex.hpp"

namespace swarmloc::lidar {

using hal::ErrorKind;
using hal::hex_byte;
using hal::make_error;

namespace {

constexpr std::array<Preset, 6> kPresets{
    Preset::balanced,      Preset::short_range_high_speed, Preset::default_range_higher_speed,
    Preset::maximum_range, Preset::high_sensitivity,       Preset::low_sensitivity};

// The LIDAR-Lite's "no return" reading: a peak below the noise threshold is reported as 1 cm
// (Garmin theory of operation); 0 is what a unit in its known bad state returns (PX4 ll40ls).
constexpr std::uint16_t kNoReturnMaxCm = 1;

}  // namespace

std::string DeviceStatus::describe() const {
  std::string s;
  auto add = [&](bool on, const char* name) {
    if (!on) return;
    if (!s.empty()) s += ' ';
    s += name;
  };
  add(busy(), "busy");
  add(healthy(), "healthy");
  add(!healthy(), "unhealthy");
  add(reference_overflow(), "reference-overflow");
  add(signal_overflow(), "signal-overflow");
  add(invalid_signal(), "invalid-signal");
  add(secondary_return(), "secondary-return");
  add(process_error(), "process-error");
  return s;
}

PresetRegisters preset_registers(Preset p) noexcept {
  // Garmin LIDARLite_Arduino_Library configure(): registers 0x02, 0x04, 0x1c in that order.
  switch (p) {
    case Preset::balanced:
      return {0x80, 0x08, 0x00};
    case Preset::short_range_high_speed:
      return {0x1d, 0x08, 0x00};
    case Preset::default_range_higher_speed:
      return {0x80, 0x00, 0x00};
    case Preset::maximum_range:
      return {0xff, 0x08, 0x00};
    case Preset::high_sensitivity:
      return {0x80, 0x08, 0x80};
    case Preset::low_sensitivity:
      return {0x80, 0x08, 0xb0};
  }
  return {0x80, 0x08, 0x00};
}

std::string_view to_string(Preset p) noexcept {
  switch (p) {
    case Preset::balanced:
      return "balanced";
    case Preset::short_range_high_speed:
      return "short-range-high-speed";
    case Preset::default_range_higher_speed:
      return "default-range-higher-speed";
    case Preset::maximum_range:
      return "maximum-range";
    case Preset::high_sensitivity:
      return "high-sensitivity";
    case Preset::low_sensitivity:
      return "low-sensitivity";
  }
  return "?";
}

std::span<const Preset> all_presets() noexcept {
  return kPresets;
}

Result<Preset> parse_preset(std::string_view name) {
  for (Preset p : kPresets)
    if (name == to_string(p)) return p;
  if (name == "default") return Preset::balanced;
  unsigned n = 0;
  const auto [ptr, ec] = std::from_chars(name.data(), name.data() + name.size(), n);
  if (ec == std::errc{} && ptr == name.data() + name.size() && n < kPresets.size())
    return kPresets[n];
  std::string known;
  for (Preset p : kPresets) known += (known.empty() ? "" : ", ") + std::string(to_string(p));
  return make_error(ErrorKind::invalid_argument, "unknown LIDAR-Lite preset '" + std::string(name) +
                                                     "' (known: " + known + ", or 0..5)");
}

std::string_view to_string(InvalidReason r) noexcept {
  switch (r) {
    case InvalidReason::none:
      return "none";
    case InvalidReason::invalid_signal:
      return "invalid-signal";
    case InvalidReason::weak_return:
      return "weak-return";
    case InvalidReason::low_signal_strength:
      return "low-signal-strength";
    case InvalidReason::process_error:
      return "process-error";
    case InvalidReason::unhealthy:
      return "unhealthy";
  }
  return "?";
}

std::string_view to_string(RecoveryEvent::Kind k) noexcept {
  return k == RecoveryEvent::Kind::power_cycle ? "power-cycle" : "reset";
}

Status validate(const LidarConfig& c) {
  auto bad = [](const std::string& m) {
    return make_error(ErrorKind::invalid_argument, "LIDAR-Lite config: " + m);
  };
  if (c.address < 0x08 || c.address > 0x77)
    return bad("address " + hex_byte(c.address) + " is outside the 7-bit range 0x08..0x77");
  if (c.address != reg::kDefaultAddress && (c.address & 1U) != 0)
    return bad("address " + hex_byte(c.address) +
               " is odd; the LIDAR-Lite v3 only takes even addresses");
  if (c.bias_correction_period == 0) return bad("bias_correction_period must be >= 1");
  if (c.io_timeout <= Duration::zero()) return bad("io_timeout must be positive");
  if (c.busy_timeout <= Duration::zero()) return bad("busy_timeout must be positive");
  if (c.busy_poll_interval <= Duration::zero()) return bad("busy_poll_interval must be positive");
  if (c.startup_time < Duration::zero()) return bad("startup_time must not be negative");
  if (c.power_off_time <= Duration::zero()) return bad("power_off_time must be positive");
  if (c.failures_before_recovery == 0) return bad("failures_before_recovery must be >= 1");
  return {};
}

LidarLiteV3::LidarLiteV3(hal::I2cBus& bus, hal::Clock& clock, LidarConfig config,
                         hal::GpioLine* power_enable)
    : clock_(clock),
      config_(std::move(config)),
      power_(power_enable),
      // "This device does not work with repeated START conditions" (Operation Manual p. 6):
      // pointer write, STOP, read. A write is one [reg, value] burst: since the Aug-2018 FPGA
      // change a write with fewer than three bytes cannot set a register.
      dev_(bus, config_.address, hal::I2cFraming::stop_between, config_.io_timeout, "LIDAR-Lite") {
  dev_.set_read_retries(config_.read_retries);
}

std::uint8_t LidarLiteV3::address() const {
  std::lock_guard lock(mutex_);
  return dev_.address();
}

// ---- register access -------------------------------------------------------------------

Result<std::array<std::uint8_t, 2>> LidarLiteV3::read_pair(std::uint8_t high_reg) {
  std::array<std::uint8_t, 2> v{};
  SWARMLOC_TRY(dev_.read_registers(reg::auto_increment(high_reg), v));
  return v;
}

Result<std::uint8_t> LidarLiteV3::read_register(std::uint8_t r) {
  std::lock_guard lock(mutex_);
  return dev_.read_register(r);
}

Status LidarLiteV3::write_register(std::uint8_t r, std::uint8_t value) {
  std::lock_guard lock(mutex_);
  return dev_.write_register(r, value);
}

Result<DeviceStatus> LidarLiteV3::read_status() {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY_ASSIGN(const auto v, dev_.read_register(reg::kStatus));
  return DeviceStatus{v};
}

Result<std::uint16_t> LidarLiteV3::read_unit_id() {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY_ASSIGN(const auto id, read_pair(reg::kUnitIdHigh));
  return static_cast<std::uint16_t>((id[0] << 8) | id[1]);
}

Result<std::uint8_t> LidarLiteV3::read_signal_strength() {
  std::lock_guard lock(mutex_);
  return dev_.read_register(reg::kSignalStrength);
}

Result<std::int8_t> LidarLiteV3::read_velocity_cm() {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY_ASSIGN(const auto v, dev_.read_register(reg::kVelocity));
  return static_cast<std::int8_t>(v);
}

// ---- probe / configuration -------------------------------------------------------------

Result<ProbeInfo> LidarLiteV3::probe() {
  std::lock_guard lock(mutex_);
  ProbeInfo info;
  info.address = dev_.address();
  SWARMLOC_TRY_ASSIGN(const auto st,
                      dev_.read_register(reg::kStatus)
                          .with_context("no LIDAR-Lite v3 answers on " + dev_.bus().describe()));
  info.status = DeviceStatus{st};
  SWARMLOC_TRY_ASSIGN(const auto id, read_pair(reg::kUnitIdHigh));
  info.unit_id = static_cast<std::uint16_t>((id[0] << 8) | id[1]);
  SWARMLOC_TRY_ASSIGN(info.hardware_version, dev_.read_register(reg::kHardwareVersion));
  SWARMLOC_TRY_ASSIGN(info.software_version, dev_.read_register(reg::kSoftwareVersion));
  return info;
}

Status LidarLiteV3::write_preset(Preset p, std::optional<std::uint8_t> threshold_bypass) {
  const PresetRegisters r = preset_registers(p);
  SWARMLOC_TRY(dev_.write_register(reg::kSigCountVal, r.sig_count_val));
  SWARMLOC_TRY(dev_.write_register(reg::kAcqConfigReg, r.acq_config));
  return dev_.write_register(reg::kThresholdBypass, threshold_bypass.value_or(r.threshold_bypass));
}

Status LidarLiteV3::apply_configuration() {
  // After power-up or reset the unit is at 0x62 with default registers.
  if (config_.address != reg::kDefaultAddress)
    SWARMLOC_TRY(change_address_locked(config_.address, config_.disable_default_address));
  SWARMLOC_TRY(write_preset(config_.preset, config_.threshold_bypass));
  since_correction_ = 0;  // the receiver bias is unknown after a power-up
  learned_busy_[0] = learned_busy_[1] = Duration::zero();
  return {};
}

Status LidarLiteV3::initialize() {
  SWARMLOC_TRY(validate(config_));
  std::lock_guard lock(mutex_);
  if (power_ != nullptr) {
    SWARMLOC_TRY(power_->set_active(true));
    clock_.sleep_for(config_.startup_time);
  }
  // The unit may already sit at the configured address (a previous run moved it and it was
  // not power-cycled since); otherwise it is at the default.
  dev_.set_address(config_.address);
  if (config_.address != reg::kDefaultAddress) {
    if (dev_.read_register(reg::kStatus)) {
      SWARMLOC_TRY(write_preset(config_.preset, config_.threshold_bypass));
      since_correction_ = 0;
      return {};
    }
    dev_.set_address(reg::kDefaultAddress);
  }
  return apply_configuration();
}

Status LidarLiteV3::reset() {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY(dev_.write_register(reg::kAcqCommand, reg::kCmdReset));
  // The reset reloads the default address too.
  dev_.set_address(reg::kDefaultAddress);
  clock_.sleep_for(config_.startup_time);
  return apply_configuration();
}

Status LidarLiteV3::apply_preset(Preset p) {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY(write_preset(p, std::nullopt));
  learned_busy_[0] = learned_busy_[1] =
      Duration::zero();  // the acquisition time changes with the preset
  config_.preset = p;
  config_.threshold_bypass.reset();
  return {};
}

Status LidarLiteV3::set_threshold_bypass(std::uint8_t value) {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY(dev_.write_register(reg::kThresholdBypass, value));
  config_.threshold_bypass = value;
  return {};
}

Status LidarLiteV3::change_address_locked(std::uint8_t new_addr7, bool disable_default) {
  if (new_addr7 < 0x08 || new_addr7 > 0x77 || (new_addr7 & 1U) != 0)
    return make_error(ErrorKind::invalid_argument,
                      "LIDAR-Lite address " + hex_byte(new_addr7) +
                          " is not allowed: it must be an even 7-bit address in 0x08..0x76");
  SWARMLOC_TRY_ASSIGN(const auto id, read_pair(reg::kUnitIdHigh));
  SWARMLOC_TRY(dev_.write_register(reg::kI2cIdHigh, id[0]));
  SWARMLOC_TRY(dev_.write_register(reg::kI2cIdLow, id[1]));
  SWARMLOC_TRY(dev_.write_register(reg::kI2cSecAddr, new_addr7));
  // Enables the secondary address; written through the address in use.
  SWARMLOC_TRY(dev_.write_register(reg::kI2cConfig, 0x00));
  const std::uint8_t old = dev_.address();
  dev_.set_address(new_addr7);
  if (disable_default) {
    // "configure the non-default address first, then use it to write this register"
    if (auto s = dev_.write_register(reg::kI2cConfig, reg::kI2cConfigDisableDefault); !s) {
      dev_.set_address(old);
      // The address is restored first, so this one cannot be a SWARMLOC_TRY.
      return std::move(s).error().with_context("the unit did not answer at its new address " +
                                               hex_byte(new_addr7) + " (serial " + hex_byte(id[0]) +
                                               hal::hex_digits(id[1]) + ")");
    }
  } else if (!dev_.read_register(reg::kStatus)) {
    dev_.set_address(old);
    return make_error(ErrorKind::nack,
                      "the unit did not answer at its new address " + hex_byte(new_addr7));
  }
  return {};
}

Status LidarLiteV3::change_address(std::uint8_t new_addr7, bool disable_default) {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY(change_address_locked(new_addr7, disable_default));
  // Remember it so a power cycle re-applies it.
  config_.address = new_addr7;
  config_.disable_default_address = disable_default;
  return {};
}

// ---- acquisition -----------------------------------------------------------------------

Status LidarLiteV3::wait_until_ready(DeviceStatus& status, TimePoint& ready_at,
                                     TimePoint first_poll) {
  const TimePoint deadline = clock_.now() + config_.busy_timeout;
  if (first_poll > clock_.now()) clock_.sleep_until(std::min(first_poll, deadline));
  polls_ = 0;
  for (;;) {
    ++polls_;
    SWARMLOC_TRY_ASSIGN(const auto st, dev_.read_register(reg::kStatus));
    status = DeviceStatus{st};
    ready_at = clock_.now();
    if (!status.busy()) return {};
    if (ready_at >= deadline)
      return make_error(
          ErrorKind::timeout,
          "LIDAR-Lite at " + hex_byte(dev_.address()) + ": busy bit still set " +
              std::to_string(
                  std::chrono::duration_cast<std::chrono::milliseconds>(config_.busy_timeout)
                      .count()) +
              " ms after the acquisition command (STATUS " + hex_byte(status.raw) + ")");
    clock_.sleep_for(config_.busy_poll_interval);
  }
}

Result<Measurement> LidarLiteV3::acquire(bool bias_correction) {
  SWARMLOC_TRY(dev_.write_register(reg::kAcqCommand, bias_correction
                                                         ? reg::kCmdMeasureWithCorrection
                                                         : reg::kCmdMeasureNoCorrection));
  Measurement m;
  m.bias_corrected = bias_correction;
  const TimePoint commanded = clock_.now();
  Duration& learned = learned_busy_[bias_correction ? 1 : 0];
  const TimePoint first_poll =
      config_.adaptive_first_poll ? commanded + learned * 9 / 10 : commanded;
  if (auto w = wait_until_ready(m.status, m.time, first_poll); !w) {
    learned = Duration::zero();
    return std::move(w).error();
  }
  if (polls_ == 1 && learned > Duration::zero()) {
    // Ready at the first look: we slept past the end (by timer overshoot, or the unit got
    // faster). The elapsed time is only an upper bound, so shrink instead of adopting it —
    // adopting it would let overshoot feed back into ever longer sleeps.
    learned = learned * 15 / 16;
  } else {
    learned = std::min<Duration>(m.time - commanded, config_.busy_timeout / 2);
  }
  SWARMLOC_TRY_ASSIGN(const auto d, read_pair(reg::kFullDelayHigh));
  m.distance_cm = static_cast<std::uint16_t>((d[0] << 8) | d[1]);
  SWARMLOC_TRY_ASSIGN(m.signal_strength, dev_.read_register(reg::kSignalStrength));

  if (m.status.process_error())
    m.reason = InvalidReason::process_error;
  else if (m.status.invalid_signal())
    m.reason = InvalidReason::invalid_signal;
  else if (m.distance_cm <= kNoReturnMaxCm)
    m.reason = InvalidReason::weak_return;
  else if (m.signal_strength < config_.min_signal_strength)
    m.reason = InvalidReason::low_signal_strength;
  else if (!m.status.healthy())
    m.reason = InvalidReason::unhealthy;
  m.valid = m.reason == InvalidReason::none;
  return m;
}

Result<Measurement> LidarLiteV3::measure() {
  return measure_then_notify(std::nullopt);
}

Result<Measurement> LidarLiteV3::measure(bool bias_correction) {
  return measure_then_notify(bias_correction);
}

Result<Measurement> LidarLiteV3::measure_then_notify(std::optional<bool> bias_correction) {
  std::optional<RecoveryEvent> recovery;
  auto m = [&] {
    std::lock_guard lock(mutex_);
    return measure_locked(bias_correction, recovery);
  }();
  notify(recovery);
  return m;
}

Result<Measurement> LidarLiteV3::measure_locked(std::optional<bool> bias_correction,
                                                std::optional<RecoveryEvent>& recovery) {
  const bool correct = bias_correction.value_or(since_correction_ == 0);
  auto m = acquire(correct);
  if (!m) {
    hal::Error e = std::move(m).error();
    record_failure(e, recovery);
    return e;
  }
  stats_.consecutive_failures = 0;
  ++stats_.measurements;
  if (!m->valid) ++stats_.invalid;
  if (correct) ++stats_.bias_corrections;
  since_correction_ = correct ? 1 : since_correction_ + 1;
  if (since_correction_ >= config_.bias_correction_period) since_correction_ = 0;
  return m;
}

void LidarLiteV3::record_failure(const hal::Error& error, std::optional<RecoveryEvent>& recovery) {
  ++stats_.failures;
  ++stats_.consecutive_failures;
  if (stats_.consecutive_failures >= config_.failures_before_recovery)
    recovery = recover(error.describe());
}

// ---- recovery --------------------------------------------------------------------------

RecoveryEvent LidarLiteV3::recover(const std::string& cause) {
  RecoveryEvent ev;
  ev.cause = cause;
  ev.kind = power_ != nullptr ? RecoveryEvent::Kind::power_cycle : RecoveryEvent::Kind::reset;
  ++stats_.recoveries;
  stats_.consecutive_failures = 0;
  Status s;
  if (power_ != nullptr) {
    // POWER_EN low turns off the 3.3 V regulator; the address and registers are lost.
    s = power_->set_active(false);
    if (s) {
      clock_.sleep_for(config_.power_off_time);
      s = power_->set_active(true);
    }
  } else {
    s = dev_.write_register(reg::kAcqCommand, reg::kCmdReset);
  }
  if (s) {
    dev_.set_address(reg::kDefaultAddress);
    clock_.sleep_for(config_.startup_time);
    s = apply_configuration();
  }
  ev.time = clock_.now();
  ev.succeeded = s.ok();
  if (!s) ev.detail = s.error().describe();
  // Whatever the outcome, the next measurement starts from a fresh acquisition command, and
  // the next scheduled one is bias-corrected.
  since_correction_ = 0;
  recoveries_.push_back(ev);
  return ev;
}

void LidarLiteV3::notify(const std::optional<RecoveryEvent>& recovery) {
  if (!recovery) return;
  std::function<void(const RecoveryEvent&)> listener;
  {
    std::lock_guard lock(mutex_);
    listener = listener_;
  }
  if (listener) listener(*recovery);
}

Status LidarLiteV3::power_cycle(std::string cause) {
  std::optional<RecoveryEvent> ev;
  {
    std::lock_guard lock(mutex_);
    if (power_ == nullptr)
      return make_error(ErrorKind::unsupported, "LIDAR-Lite at " + hex_byte(dev_.address()) +
                                                    ": no POWER_EN line configured");
    ev = recover(cause);
  }
  notify(ev);
  if (!ev->succeeded)
    return make_error(ErrorKind::io,
                      "power cycle did not bring the LIDAR-Lite back: " + ev->detail);
  return {};
}

LidarStats LidarLiteV3::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

std::vector<RecoveryEvent> LidarLiteV3::recoveries() const {
  std::lock_guard lock(mutex_);
  return recoveries_;
}

void LidarLiteV3::set_recovery_listener(std::function<void(const RecoveryEvent&)> listener) {
  std::lock_guard lock(mutex_);
  listener_ = std::move(listener);
}

}  // namespace swarmloc::lidar
