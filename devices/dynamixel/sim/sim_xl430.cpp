#include "swarmloc/dynamixel/sim/sim_xl430.hpp"

#include <algorithm>
#include <cmath>

namespace swarmloc::dxl::sim {

namespace {
// 1 velocity unit = 0.229 rpm; 1 acceleration unit = 214.577 rev/min^2 (e-manual units).
constexpr double kStepsPerSPerVelUnit = 0.229 / 60.0 * 4096.0;
constexpr double kStepsPerS2PerAccUnit = 214.577 / 3600.0 * 4096.0;
// Position loop bandwidth of the model per unit of Position P Gain: the default gain 640
// gives 20 rad/s, a ~50 ms time constant (a modelling choice, not a datasheet figure).
constexpr double kBandwidthPerPGain = 20.0 / 640.0;
}  // namespace

SimXl430::SimXl430(std::uint8_t id, std::uint8_t firmware) : firmware_(firmware) {
  reset_eeprom(false, false);
  table_[reg::id.address] = id;
  reset_ram();
}

void SimXl430::reset_eeprom(bool keep_id, bool keep_baud) {
  const std::uint8_t id = table_[reg::id.address];
  const std::uint8_t baud = table_[reg::baud_rate.address];
  for (const auto& r : xl430_control_table())
    if (r.area() == Area::eeprom) put(r, r.initial);
  table_[reg::firmware_version.address] = firmware_;
  if (keep_id) table_[reg::id.address] = id;
  if (keep_baud) table_[reg::baud_rate.address] = baud;
}

void SimXl430::reset_ram() {
  for (const auto& r : xl430_control_table())
    if (r.area() == Area::ram) put(r, r.initial);
  put(reg::goal_pwm, get(reg::pwm_limit));
  velocity_ = 0;
  registered_.reset();
  sync_present();
  put(reg::goal_position, std::llround(position_));
}

std::uint32_t SimXl430::get(const Register& r) const {
  return get_le({table_.data() + r.address, r.size});
}

std::int64_t SimXl430::get_signed(const Register& r) const {
  return get_le_signed({table_.data() + r.address, r.size});
}

void SimXl430::put(const Register& r, std::int64_t v) {
  const auto u = static_cast<std::uint32_t>(v);
  for (std::size_t i = 0; i < r.size; ++i)
    table_[r.address + i] = static_cast<std::uint8_t>(u >> (8 * i));
}

void SimXl430::sync_present() {
  put(reg::present_position, std::llround(position_));
  put(reg::present_velocity, std::llround(velocity_ / kStepsPerSPerVelUnit));
  put(reg::position_trajectory, get_signed(reg::goal_position));
  put(reg::velocity_trajectory, std::llround(velocity_ / kStepsPerSPerVelUnit));
  const bool moving = std::abs(velocity_ / kStepsPerSPerVelUnit) > get(reg::moving_threshold);
  put(reg::moving, moving ? 1 : 0);
  put(reg::realtime_tick, static_cast<std::int64_t>(std::fmod(time_ms_, 32768.0)));
}

void SimXl430::step_locked(double dt_s) {
  while (dt_s > 0) {
    const double h = std::min(dt_s, 0.001);  // 1 ms substeps keep the P loop stable
    dt_s -= h;
    time_ms_ += h * 1000.0;
    if (get(reg::torque_enable) == 0) {
      velocity_ = 0;
      continue;
    }
    const double vlimit = get(reg::velocity_limit) * kStepsPerSPerVelUnit;
    double vmax = vlimit;
    const auto mode = static_cast<OperatingMode>(get(reg::operating_mode));
    double v_des = 0;
    if (mode == OperatingMode::position || mode == OperatingMode::extended_position) {
      if (const auto pv = get(reg::profile_velocity); pv > 0)
        vmax = std::min(vmax, pv * kStepsPerSPerVelUnit);
      const double err = static_cast<double>(get_signed(reg::goal_position)) - position_;
      const double omega = kBandwidthPerPGain * get(reg::position_p_gain);
      v_des = std::clamp(omega * err, -vmax, vmax);
      // Never step past the goal within one substep.
      if (std::abs(v_des * h) > std::abs(err)) v_des = err / h;
    } else if (mode == OperatingMode::velocity) {
      v_des = std::clamp(get_signed(reg::goal_velocity) * kStepsPerSPerVelUnit, -vlimit, vlimit);
    } else if (mode == OperatingMode::pwm) {
      const double limit = std::max<std::uint32_t>(get(reg::pwm_limit), 1);
      v_des =
          std::clamp(static_cast<double>(get_signed(reg::goal_pwm)) / limit, -1.0, 1.0) * vlimit;
    }
    if (const auto pa = get(reg::profile_acceleration); pa > 0) {
      const double dv = pa * kStepsPerS2PerAccUnit * h;
      v_des = std::clamp(v_des, velocity_ - dv, velocity_ + dv);
    }
    velocity_ = v_des;
    position_ += velocity_ * h;
  }
  sync_present();
}

void SimXl430::advance_to(hal::TimePoint t) {
  Lock lock(mutex_);
  if (last_time_ && t > *last_time_)
    step_locked(std::chrono::duration<double>(t - *last_time_).count());
  if (!last_time_ || t > *last_time_) last_time_ = t;
}

void SimXl430::step(hal::Duration dt) {
  Lock lock(mutex_);
  step_locked(std::chrono::duration<double>(dt).count());
  if (last_time_) *last_time_ += dt;
}

std::uint8_t SimXl430::id() const {
  Lock lock(mutex_);
  return table_[reg::id.address];
}

std::uint32_t SimXl430::baud() const {
  Lock lock(mutex_);
  return baud_from_code(table_[reg::baud_rate.address]).value_or(57600);
}

hal::Duration SimXl430::return_delay() const {
  Lock lock(mutex_);
  return std::chrono::microseconds(2 * table_[reg::return_delay_time.address]);
}

bool SimXl430::responsive(hal::TimePoint t) const {
  Lock lock(mutex_);
  return t >= boot_until_;
}

std::uint8_t SimXl430::error_byte(ServoError e) const {
  return static_cast<std::uint8_t>(static_cast<std::uint8_t>(e) |
                                   (table_[reg::hardware_error_status.address] ? kAlertBit : 0));
}

void SimXl430::apply_faults(SimReply& r) {
  if (faults_.empty()) return;
  Fault& f = faults_.front();
  switch (f.kind) {
    case FaultKind::drop:
      r.bytes.clear();
      break;
    case FaultKind::corrupt:
      r.bytes[r.bytes.size() - 3] ^= 0x5A;
      break;
    case FaultKind::corrupt_length:
      // LEN 40 on a short reply: what crashed DynamixelSDK's 11-byte buffer.
      r.bytes[5] = 40;
      r.bytes[6] = 0;
      break;
    case FaultKind::garbage: {
      // Line noise with a false header (FF FF FD 00, ID 1, LEN 48) in it.
      static constexpr std::uint8_t kJunk[] = {0x00, 0x13, 0xFF, 0xFF, 0xFD, 0x07, 0xFF, 0xFF,
                                               0xFD, 0x00, 0x01, 0x30, 0x00, 0x55, 0xAA, 0xFF};
      r.bytes.insert(r.bytes.begin(), std::begin(kJunk), std::end(kJunk));
      break;
    }
    case FaultKind::late:
      r.delay += f.delay;
      break;
  }
  if (--f.count <= 0) faults_.pop_front();
}

std::optional<SimReply> SimXl430::reply_locked(ServoError err, std::span<const std::uint8_t> params,
                                               bool is_read_or_ping, bool is_ping) {
  const std::uint8_t srl = table_[reg::status_return_level.address];
  // Status Return Level: 0 = Ping only, 1 = Ping and Read, 2 = everything.
  if (!is_ping && (srl == 0 || (srl == 1 && !is_read_or_ping))) return std::nullopt;
  SimReply r{encode_status(reply_id_, error_byte(err), params),
             std::chrono::microseconds(2 * table_[reg::return_delay_time.address])};
  apply_faults(r);
  if (r.bytes.empty()) return std::nullopt;
  return r;
}

std::vector<std::uint8_t> SimXl430::read_locked(std::uint16_t address, std::uint16_t length) const {
  // Addresses between items read as 0, like the real table.
  return {table_.begin() + address, table_.begin() + address + length};
}

ServoError SimXl430::write_locked(std::uint16_t address, std::span<const std::uint8_t> data,
                                  bool apply) {
  const std::size_t end = address + data.size();
  if (data.empty() || end > kControlTableSize) return ServoError::access;
  const bool torque = table_[reg::torque_enable.address] != 0;
  const auto mode = static_cast<OperatingMode>(table_[reg::operating_mode.address]);
  for (std::size_t pos = address; pos < end;) {
    const Register* r = find_register_at(static_cast<std::uint16_t>(pos));
    if (r == nullptr || !r->writable()) return ServoError::access;
    if (pos + r->size > end) return ServoError::data_length;
    if (r->area() == Area::eeprom && torque) return ServoError::access;  // EEPROM locked
    const auto bytes = data.subspan(pos - address, r->size);
    const std::int64_t v =
        r->is_signed ? get_le_signed(bytes) : static_cast<std::int64_t>(get_le(bytes));
    if (v < r->min || v > r->max) return ServoError::data_range;
    if (r->address == reg::operating_mode.address && !is_valid_operating_mode(v))
      return ServoError::data_range;
    if (r->address == reg::goal_position.address && mode == OperatingMode::position &&
        (v < get(reg::min_position_limit) || v > get(reg::max_position_limit)))
      return ServoError::data_limit;
    if (r->address == reg::goal_velocity.address && std::abs(v) > get(reg::velocity_limit))
      return ServoError::data_limit;
    if (r->address == reg::goal_pwm.address && std::abs(v) > get(reg::pwm_limit))
      return ServoError::data_limit;
    if (r->address == reg::torque_enable.address && v == 1 &&
        (table_[reg::hardware_error_status.address] & table_[reg::shutdown.address]))
      return ServoError::result_fail;  // after a shutdown only REBOOT re-enables torque
    pos += r->size;
  }
  if (apply) {
    const std::uint8_t old_mode = table_[reg::operating_mode.address];
    std::copy(data.begin(), data.end(), table_.begin() + address);
    if (address <= reg::operating_mode.address && end > reg::operating_mode.address &&
        table_[reg::operating_mode.address] != old_mode)
      after_write(reg::operating_mode.address, 1);
  }
  return ServoError::none;
}

void SimXl430::after_write(std::uint16_t address, std::size_t) {
  if (address == reg::operating_mode.address) {
    // e-manual: a mode change resets the gains to the mode's defaults, the profile to 0 and
    // Goal PWM to PWM Limit; Present Position is re-based.
    for (const Register* r :
         {&reg::velocity_i_gain, &reg::velocity_p_gain, &reg::position_d_gain,
          &reg::position_i_gain, &reg::position_p_gain, &reg::feedforward_2nd_gain,
          &reg::feedforward_1st_gain, &reg::profile_velocity, &reg::profile_acceleration})
      put(*r, r->initial);
    put(reg::goal_pwm, get(reg::pwm_limit));
    if (static_cast<OperatingMode>(table_[reg::operating_mode.address]) == OperatingMode::position)
      position_ = std::fmod(std::fmod(position_, 4096.0) + 4096.0, 4096.0);
    sync_present();
    put(reg::goal_position, std::llround(position_));
  }
}

std::optional<SimReply> SimXl430::read_instruction_locked(std::span<const std::uint8_t> p) {
  if (p.size() != 4) return reply_locked(ServoError::data_length, {}, true, false);
  const auto addr = static_cast<std::uint16_t>(p[0] | (p[1] << 8));
  const auto len = static_cast<std::uint16_t>(p[2] | (p[3] << 8));
  if (len == 0 || addr + len > kControlTableSize)
    return reply_locked(ServoError::access, {}, true, false);
  return reply_locked(ServoError::none, read_locked(addr, len), true, false);
}

std::optional<SimReply> SimXl430::factory_reset_locked(bool broadcast,
                                                       std::span<const std::uint8_t> p,
                                                       hal::TimePoint t) {
  const std::uint8_t mode = p.empty() ? 0xFF : p[0];
  if (broadcast && mode == 0xFF) return std::nullopt;  // ignored by X-series FW >= 42
  if (mode != 0xFF && mode != 0x01 && mode != 0x02)
    return reply_locked(ServoError::data_range, {}, false, false);
  std::optional<SimReply> out = reply_locked(ServoError::none, {}, false, false);
  reset_eeprom(mode != 0xFF, mode == 0x02);
  reset_ram();
  boot_until_ = t + boot_time_;
  return out;
}

std::optional<SimReply> SimXl430::clear_locked(std::span<const std::uint8_t> p) {
  static constexpr std::uint8_t kMultiTurn[] = {0x01, 0x44, 0x58, 0x4C, 0x22};
  if (!std::equal(p.begin(), p.end(), std::begin(kMultiTurn), std::end(kMultiTurn)))
    return reply_locked(ServoError::data_range, {}, false, false);
  if (table_[reg::moving.address])
    return reply_locked(ServoError::result_fail, {}, false, false);  // only while stopped
  const double shift = std::floor(position_ / 4096.0) * 4096.0;
  position_ -= shift;
  put(reg::goal_position, get_signed(reg::goal_position) - static_cast<std::int64_t>(shift));
  sync_present();
  return reply_locked(ServoError::none, {}, false, false);
}

std::optional<SimReply> SimXl430::handle(Instruction ins, bool broadcast,
                                         std::span<const std::uint8_t> p, hal::TimePoint t) {
  Lock lock(mutex_);
  ++handled_;
  reply_id_ = table_[reg::id.address];
  std::optional<SimReply> out;
  const auto addr = [&] { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); };
  switch (ins) {
    case Instruction::ping: {
      const std::uint8_t params[] = {table_[0], table_[1], firmware_};
      out = reply_locked(ServoError::none, params, true, true);
      break;
    }
    case Instruction::read:
      out = read_instruction_locked(p);
      break;
    case Instruction::write: {
      const ServoError e =
          p.size() < 3 ? ServoError::data_length : write_locked(addr(), p.subspan(2), true);
      out = reply_locked(e, {}, false, false);
      break;
    }
    case Instruction::reg_write: {
      ServoError e =
          p.size() < 3 ? ServoError::data_length : write_locked(addr(), p.subspan(2), false);
      if (e == ServoError::none) {
        registered_.emplace(addr(), std::vector<std::uint8_t>(p.begin() + 2, p.end()));
        table_[reg::registered_instruction.address] = 1;
      }
      out = reply_locked(e, {}, false, false);
      break;
    }
    case Instruction::action: {
      ServoError e = ServoError::instruction;  // Action without Reg Write
      if (registered_) {
        e = write_locked(registered_->first, registered_->second, true);
        registered_.reset();
        table_[reg::registered_instruction.address] = 0;
      }
      out = reply_locked(e, {}, false, false);
      break;
    }
    case Instruction::reboot:
      out = reply_locked(ServoError::none, {}, false, false);
      boot_until_ = t + boot_time_;
      reset_ram();
      break;
    case Instruction::factory_reset:
      // A broadcast is never answered: handle()'s nullopt below, as for the ignored one.
      out = factory_reset_locked(broadcast, p, t);
      break;
    case Instruction::clear:
      out = clear_locked(p);
      break;
    default:
      out = reply_locked(ServoError::instruction, {}, false, false);
      break;
  }
  if (broadcast && ins != Instruction::ping) return std::nullopt;
  return out;
}

std::optional<SimReply> SimXl430::handle_group_read(std::uint16_t address, std::uint16_t length,
                                                    hal::TimePoint) {
  Lock lock(mutex_);
  ++handled_;
  reply_id_ = table_[reg::id.address];
  if (length == 0 || address + length > kControlTableSize)
    return reply_locked(ServoError::access, {}, true, false);
  return reply_locked(ServoError::none, read_locked(address, length), true, false);
}

std::optional<std::vector<std::uint8_t>> SimXl430::fast_slot(std::uint16_t address,
                                                             std::uint16_t length, hal::TimePoint) {
  Lock lock(mutex_);
  ++handled_;
  if (table_[reg::status_return_level.address] == 0) return std::nullopt;
  if (!faults_.empty() && faults_.front().kind == FaultKind::drop) {
    if (--faults_.front().count <= 0) faults_.pop_front();
    return std::nullopt;
  }
  std::vector<std::uint8_t> slot{error_byte(ServoError::none), table_[reg::id.address]};
  if (length == 0 || address + length > kControlTableSize) {
    slot[0] = error_byte(ServoError::access);
    slot.resize(2 + length, 0);
  } else {
    const auto d = read_locked(address, length);
    slot.insert(slot.end(), d.begin(), d.end());
  }
  return slot;
}

void SimXl430::apply_group_write(std::uint16_t address, std::span<const std::uint8_t> data) {
  Lock lock(mutex_);
  ++handled_;
  (void)write_locked(address, data, true);
}

void SimXl430::inject(Fault f) {
  Lock lock(mutex_);
  if (f.count > 0) faults_.push_back(f);
}

void SimXl430::inject_hardware_error(std::uint8_t bits) {
  Lock lock(mutex_);
  table_[reg::hardware_error_status.address] |= bits;
  if (bits & hw_error::overheating)
    table_[reg::present_temperature.address] =
        static_cast<std::uint8_t>(table_[reg::temperature_limit.address] + 1);
  if (bits & hw_error::input_voltage)
    put(reg::present_input_voltage, 50);  // 5.0 V: below the 6.0 V limit
  if (bits & table_[reg::shutdown.address]) {
    table_[reg::torque_enable.address] = 0;  // shutdown: torque off, output 0 %
    velocity_ = 0;
  }
}

void SimXl430::set_present_load(std::int16_t load) {
  Lock lock(mutex_);
  put(reg::present_load, std::clamp<std::int16_t>(load, -1000, 1000));
}

void SimXl430::set_present_temperature(std::uint8_t deg_c) {
  Lock lock(mutex_);
  table_[reg::present_temperature.address] = deg_c;
}

void SimXl430::set_present_input_voltage(std::uint16_t decivolts) {
  Lock lock(mutex_);
  put(reg::present_input_voltage, decivolts);
}

void SimXl430::set_present_position_steps(std::int32_t steps) {
  Lock lock(mutex_);
  position_ = steps;
  sync_present();
}

std::int32_t SimXl430::present_position_steps() const {
  Lock lock(mutex_);
  return static_cast<std::int32_t>(std::llround(position_));
}

double SimXl430::present_velocity_steps_per_s() const {
  Lock lock(mutex_);
  return velocity_;
}

bool SimXl430::torque_on() const {
  Lock lock(mutex_);
  return table_[reg::torque_enable.address] != 0;
}

std::uint32_t SimXl430::peek(std::uint16_t address, std::uint8_t size) const {
  Lock lock(mutex_);
  if (address + size > kControlTableSize) return 0;
  return get_le({table_.data() + address, size});
}

void SimXl430::poke(std::uint16_t address, std::uint8_t size, std::uint32_t value) {
  Lock lock(mutex_);
  if (address + size > kControlTableSize) return;
  for (std::size_t i = 0; i < size; ++i)
    table_[address + i] = static_cast<std::uint8_t>(value >> (8 * i));
  if (address <= reg::present_position.address && address + size > reg::present_position.address)
    position_ = static_cast<double>(get_signed(reg::present_position));
}

void SimXl430::power_cycle() {
  Lock lock(mutex_);
  reset_ram();
  boot_until_ = last_time_.value_or(hal::TimePoint{}) + boot_time_;
}

void SimXl430::set_boot_time(hal::Duration d) {
  Lock lock(mutex_);
  boot_time_ = d;
}

std::uint64_t SimXl430::instructions_handled() const {
  Lock lock(mutex_);
  return handled_;
}

}  // namespace swarmloc::dxl::sim
