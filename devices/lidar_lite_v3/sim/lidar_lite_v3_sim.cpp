#include "swarmloc/lidar_lite_v3/sim/lidar_lite_v3_sim.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "swarmloc/lidar_lite_v3/registers.hpp"

namespace swarmloc::lidar::sim {

using hal::ErrorKind;
using hal::make_error;
using hal::Status;

namespace {

// Rate model. The manual gives ~270 Hz typical update rate with default settings, ~650 Hz
// in fast mode and >1000 Hz at short range only (datasheet, "Update rate"); busy time grows with
// the maximum acquisition count (SIG_COUNT_VAL). These constants reproduce those figures with the
// presets: 0x80 -> ~2.6 ms, 0x1d -> ~0.8 ms, quick termination at 0x80 -> ~1.5 ms.
constexpr hal::Duration kAcqOverhead = std::chrono::microseconds{300};
constexpr hal::Duration kPerAcquisitionCount = std::chrono::microseconds{18};
constexpr hal::Duration kBiasCorrectionTime = std::chrono::microseconds{400};
// Quick termination ends early on a strong return (our "strong": under 10 m).
constexpr double kQuickTerminationFactor = 0.5;
constexpr double kStrongReturnMm = 10000.0;

// Receiver bias drift without correction (the manual asks for a correction every 100
// measurements but gives no number): grows per uncorrected acquisition up to a cap. A unit
// just powered up carries the full cap until its first corrected acquisition.
constexpr double kBiasDriftPerAcqCm = 0.01;
constexpr double kBiasDriftCapCm = 1.5;
constexpr std::uint64_t kUnknownBias = std::numeric_limits<std::uint32_t>::max();

// Arbitrary version bytes (the v3 register table does not document 0x41 / 0x4f).
constexpr std::uint8_t kHardwareVersion = 0x15;
constexpr std::uint8_t kSoftwareVersion = 0x1c;

}  // namespace

LidarLiteV3Sim::LidarLiteV3Sim(hal::Clock& clock, std::uint16_t serial, std::uint64_t seed)
    : RegisterFileTarget(reg::kDefaultAddress, AutoIncrement::msb_flag),
      clock_(clock),
      serial_(serial),
      rng_(seed) {
  for (std::uint8_t r :
       {reg::kStatus, reg::kVelocity, reg::kPeakCorr, reg::kNoisePeak, reg::kSignalStrength,
        reg::kFullDelayHigh, reg::kFullDelayLow, reg::kLastDelayHigh, reg::kLastDelayLow,
        reg::kUnitIdHigh, reg::kUnitIdLow, reg::kHardwareVersion, reg::kSoftwareVersion})
    set_writable(r, false);
  load_defaults();
  ready_at_ = clock_.now();  // constructed "already powered and started"
}

void LidarLiteV3Sim::load_defaults() {
  for (int r = 0; r < 256; ++r) set_reg(static_cast<std::uint8_t>(r), 0);
  set_reg(reg::kStatus, reg::kStatusHealth);
  set_reg(reg::kSigCountVal, 0x80);
  set_reg(reg::kAcqConfigReg, 0x08);
  set_reg(reg::kOuterLoopCount, 0x01);
  set_reg(reg::kRefCountVal, 0x05);
  set_reg(reg::kMeasureDelay, 0x14);
  set_reg(reg::kUnitIdHigh, static_cast<std::uint8_t>(serial_ >> 8));
  set_reg(reg::kUnitIdLow, static_cast<std::uint8_t>(serial_ & 0xff));
  set_reg(reg::kHardwareVersion, kHardwareVersion);
  set_reg(reg::kSoftwareVersion, kSoftwareVersion);
  busy_ = false;
  secondary_unlocked_ = false;
  secondary_enabled_ = false;
  secondary_address_ = 0;
  default_disabled_ = false;
  last_distance_cm_ = 0;
  since_correction_ = kUnknownBias;
}

bool LidarLiteV3Sim::starting_up() const {
  return clock_.now() < ready_at_;
}

bool LidarLiteV3Sim::acknowledges(std::uint8_t addr7) const {
  std::lock_guard lock(mutex_);
  if (!powered_ || locked_up_ || starting_up()) return false;
  if (addr7 == reg::kDefaultAddress && !default_disabled_) return true;
  return secondary_enabled_ && addr7 == secondary_address_;
}

Status LidarLiteV3Sim::count_transaction() {
  ++transactions_;
  for (const Fault& f : faults_)
    if (f.kind == FaultKind::nack_every && f.n > 0 && transactions_ % f.n == 0) {
      ++stats_.nacks;
      return make_error(ErrorKind::nack,
                        "simulated LIDAR-Lite NACK (nack-every=" + std::to_string(f.n) + ")");
    }
  return {};
}

Status LidarLiteV3Sim::on_write(std::uint8_t addr7, std::span<const std::uint8_t> bytes,
                                bool stop) {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY(count_transaction());
  // The device needs a STOP to latch the pointer; a write ended by a repeated START is lost.
  if (!stop) return {};
  return RegisterFileTarget::on_write(addr7, bytes, stop);
}

Status LidarLiteV3Sim::on_read(std::uint8_t addr7, std::span<std::uint8_t> out,
                               bool after_repeated_start) {
  std::lock_guard lock(mutex_);
  SWARMLOC_TRY(count_transaction());
  if (after_repeated_start) {
    // The manual forbids repeated START (p. 6); field reports: the v3 then answers zeros.
    ++stats_.repeated_start_reads;
    std::fill(out.begin(), out.end(), std::uint8_t{0});
    return {};
  }
  return RegisterFileTarget::on_read(addr7, out, after_repeated_start);
}

hal::Duration LidarLiteV3Sim::acquisition_time_locked(bool bias_correction) const {
  const std::uint8_t acq = reg(reg::kAcqConfigReg);
  double counts = reg(reg::kSigCountVal);
  const bool quick_termination = (acq & reg::kAcqQuickTerminationDisabled) == 0;
  if (quick_termination && true_range_mm_ < kStrongReturnMm) counts *= kQuickTerminationFactor;
  hal::Duration t = kAcqOverhead + hal::Duration{static_cast<hal::Duration::rep>(
                                       counts * static_cast<double>(kPerAcquisitionCount.count()))};
  if (bias_correction) t += kBiasCorrectionTime;
  return t;
}

hal::Duration LidarLiteV3Sim::acquisition_time(bool bias_correction) const {
  std::lock_guard lock(mutex_);
  return acquisition_time_locked(bias_correction);
}

void LidarLiteV3Sim::start_acquisition(bool bias_correction) {
  if (hang_armed_) {
    if (hang_countdown_ == 0) {
      hang_armed_ = false;
      locked_up_ = true;  // the command is taken, then the unit stops answering
      return;
    }
    --hang_countdown_;
  }
  if (stuck_busy_armed_) {
    stuck_busy_armed_ = false;
    stuck_busy_ = true;
  }
  busy_ = true;
  pending_bias_correction_ = bias_correction;
  pending_range_mm_ = true_range_mm_;
  busy_until_ = clock_.now() + acquisition_time_locked(bias_correction);
}

void LidarLiteV3Sim::finish_acquisition_if_due() {
  if (!busy_ || stuck_busy_ || clock_.now() < busy_until_) return;
  busy_ = false;
  ++stats_.acquisitions;
  if (pending_bias_correction_) {
    ++stats_.bias_corrections;
    since_correction_ = 0;
  } else if (since_correction_ < kUnknownBias) {
    ++since_correction_;
  }
  const double d = pending_range_mm_;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const bool weak =
      d < kMinRangeMm || d > kMaxRangeMm || (weak_return_p_ > 0 && u(rng_) < weak_return_p_);
  std::uint8_t status = reg::kStatusHealth;
  std::uint16_t cm = 1;
  std::uint8_t strength = 0;
  if (weak) {
    status |= reg::kStatusInvalidSignal;
    strength = static_cast<std::uint8_t>(2 + rng_() % 6);
  } else {
    const double drift =
        std::min(kBiasDriftCapCm, kBiasDriftPerAcqCm * static_cast<double>(since_correction_));
    std::normal_distribution<double> noise(0.0, 1.0);
    const double reading = model_.k * d + model_.b + drift + model_.sigma_at(d) * noise(rng_);
    cm = static_cast<std::uint16_t>(std::clamp(std::lround(reading), 2L, 65535L));
    // Return strength falls with range; a close target saturates the receiver.
    strength =
        static_cast<std::uint8_t>(std::clamp(255.0 * std::pow(2000.0 / d, 0.8), 10.0, 255.0));
    if (d < 300.0) status |= reg::kStatusSignalOverflow;
  }
  const int velocity =
      std::clamp(static_cast<int>(cm) - static_cast<int>(last_distance_cm_), -128, 127);
  set_reg(reg::kLastDelayHigh, reg(reg::kFullDelayHigh));
  set_reg(reg::kLastDelayLow, reg(reg::kFullDelayLow));
  set_reg(reg::kFullDelayHigh, static_cast<std::uint8_t>(cm >> 8));
  set_reg(reg::kFullDelayLow, static_cast<std::uint8_t>(cm & 0xff));
  set_reg(reg::kSignalStrength, strength);
  set_reg(reg::kVelocity, static_cast<std::uint8_t>(static_cast<std::int8_t>(velocity)));
  set_reg(reg::kStatus, status);
  last_distance_cm_ = cm;
}

Status LidarLiteV3Sim::write_register(std::uint8_t r, std::uint8_t value) {
  finish_acquisition_if_due();
  switch (r) {
    case reg::kAcqCommand:
      if (value == reg::kCmdReset) {
        ++stats_.resets;
        load_defaults();
        stuck_busy_ = false;
        ready_at_ = clock_.now() + kStartupTime;
      } else if (value == reg::kCmdMeasureNoCorrection || value == reg::kCmdMeasureWithCorrection) {
        start_acquisition(value == reg::kCmdMeasureWithCorrection);
      }
      return {};
    case reg::kI2cSecAddr: {
      const std::uint16_t unlocked =
          static_cast<std::uint16_t>((reg(reg::kI2cIdHigh) << 8) | reg(reg::kI2cIdLow));
      // Accepted only after the serial number was written back, and only even addresses.
      if (unlocked == serial_ && (value & 1U) == 0 && value >= 0x08 && value <= 0x77) {
        secondary_address_ = value;
        secondary_unlocked_ = true;
      }
      return RegisterFileTarget::write_register(r, value);
    }
    case reg::kI2cConfig:
      if (secondary_unlocked_) secondary_enabled_ = true;
      default_disabled_ = secondary_enabled_ && (value & reg::kI2cConfigDisableDefault) != 0;
      return RegisterFileTarget::write_register(r, value);
    default:
      return RegisterFileTarget::write_register(r, value);
  }
}

std::uint8_t LidarLiteV3Sim::read_register(std::uint8_t r) {
  finish_acquisition_if_due();
  if (r == reg::kStatus) {
    std::uint8_t s = reg(reg::kStatus) & static_cast<std::uint8_t>(~reg::kStatusBusy);
    if (busy_) s |= reg::kStatusBusy;
    return s;
  }
  // Write-only registers read as 0 (post-2018 units answer 0x00 for undefined registers).
  if (r == reg::kI2cIdHigh || r == reg::kI2cIdLow || r == reg::kI2cSecAddr) return 0;
  return reg(r);
}

void LidarLiteV3Sim::set_true_range_mm(double mm) {
  std::lock_guard lock(mutex_);
  true_range_mm_ = mm;
}

void LidarLiteV3Sim::set_unit_model(UnitModel model) {
  std::lock_guard lock(mutex_);
  model_ = std::move(model);
}

void LidarLiteV3Sim::set_weak_return_probability(double p) {
  std::lock_guard lock(mutex_);
  weak_return_p_ = std::clamp(p, 0.0, 1.0);
}

void LidarLiteV3Sim::inject(Fault fault) {
  std::lock_guard lock(mutex_);
  switch (fault.kind) {
    case FaultKind::nack_every:
      faults_.push_back(fault);
      break;
    case FaultKind::hang_after:
      hang_armed_ = true;
      hang_countdown_ = fault.n;
      break;
    case FaultKind::stuck_busy:
      stuck_busy_armed_ = true;
      break;
  }
}

void LidarLiteV3Sim::clear_faults() {
  std::lock_guard lock(mutex_);
  faults_.clear();
  hang_armed_ = false;
  stuck_busy_armed_ = false;
}

void LidarLiteV3Sim::set_powered(bool on) {
  std::lock_guard lock(mutex_);
  if (on == powered_) return;
  powered_ = on;
  if (on) {
    ++stats_.power_ups;
    load_defaults();
    locked_up_ = false;
    stuck_busy_ = false;
    ready_at_ = clock_.now() + kStartupTime;
  }
}

bool LidarLiteV3Sim::powered() const {
  std::lock_guard lock(mutex_);
  return powered_;
}

void LidarLiteV3Sim::follow_power_line(hal::mock::MockGpioLine& line) {
  line.set_listener([this](bool level, hal::TimePoint) { set_powered(level); });
  set_powered(line.level());
}

bool LidarLiteV3Sim::locked_up() const {
  std::lock_guard lock(mutex_);
  return locked_up_;
}

SimStats LidarLiteV3Sim::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace swarmloc::lidar::sim
