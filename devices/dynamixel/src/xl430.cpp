#include "swarmloc/dynamixel/xl430.hpp"

namespace swarmloc::dxl {

using hal::ErrorKind;
using hal::make_error;

Feedback decode_feedback(std::span<const std::uint8_t> d, bool alert) {
  Feedback f;
  if (d.size() < kFeedbackLength) return f;
  // Offsets relative to Present Load (126).
  f.load = static_cast<std::int16_t>(get_le_signed(d.subspan(0, 2)));
  f.velocity = static_cast<std::int32_t>(get_le_signed(d.subspan(2, 4)));
  f.position = static_cast<std::int32_t>(get_le_signed(d.subspan(6, 4)));
  f.input_voltage = static_cast<std::uint16_t>(get_le(d.subspan(18, 2)));
  f.temperature = d[20];
  f.alert = alert;
  return f;
}

Xl430::Xl430(Bus& bus, std::uint8_t id, AngleMap angles) : bus_(bus), id_(id), angles_(angles) {}

hal::Status Xl430::check_reply(const hal::Result<Reply>& r, const Register* item) {
  if (!r) return r.error();
  alert_ = r->alert();
  last_error_ = r->servo_error();
  if (r->ok()) return {};
  std::string what =
      item ? std::string(item->name) + " (address " + std::to_string(item->address) + ")" : "";
  auto e = r->check().error();
  if (!what.empty()) e.message += " [" + what + "]";
  return e;
}

hal::Result<PingInfo> Xl430::probe() {
  auto p = bus_.ping(id_);
  if (!p) return p;
  alert_ = p->alert();
  if (p->model != kModelNumber)
    return make_error(ErrorKind::unsupported,
                      "ID " + std::to_string(id_) + " is model " + std::to_string(p->model) +
                          ", not an XL430-W250 (" + std::to_string(kModelNumber) + ")");
  return p;
}

hal::Result<std::int64_t> Xl430::read(const Register& r) {
  auto rep = bus_.read(id_, r.address, r.size);
  SWARMLOC_TRY(check_reply(rep, &r));
  return r.is_signed ? rep->signed_value() : static_cast<std::int64_t>(rep->value());
}

hal::Status Xl430::write(const Register& r, std::int64_t value) {
  last_error_ = ServoError::none;
  SWARMLOC_TRY(validate_write(r, value));
  if (r.area() == Area::eeprom) {
    SWARMLOC_TRY_ASSIGN(auto torque, read(reg::torque_enable));
    if (torque != 0) {
      // Not sent: it is exactly what the servo would refuse with, so report that number.
      last_error_ = ServoError::access;
      return make_error(ErrorKind::invalid_argument,
                        "refusing to write " + std::string(r.name) + " (EEPROM, address " +
                            std::to_string(r.address) + ") on ID " + std::to_string(id_) +
                            " while torque is on: the EEPROM is locked and the servo would "
                            "answer Access Error; set torque_enable 0 first");
    }
  }
  std::vector<std::uint8_t> data;
  put_le(data, static_cast<std::uint32_t>(value), r.size);
  return check_reply(bus_.write(id_, r.address, data), &r);
}

hal::Result<std::int64_t> Xl430::get(std::string_view name) {
  const Register* r = find_register(name);
  if (!r)
    return make_error(ErrorKind::not_found,
                      "no control-table item named '" + std::string(name) + "'");
  return read(*r);
}

hal::Status Xl430::set(std::string_view name, std::int64_t value) {
  const Register* r = find_register(name);
  if (!r)
    return make_error(ErrorKind::not_found,
                      "no control-table item named '" + std::string(name) + "'");
  return write(*r, value);
}

hal::Status Xl430::set_torque(bool on) {
  return write(reg::torque_enable, on ? 1 : 0);
}

hal::Result<bool> Xl430::torque_enabled() {
  SWARMLOC_TRY_ASSIGN(auto v, read(reg::torque_enable));
  return v != 0;
}

hal::Status Xl430::set_operating_mode(OperatingMode mode) {
  return write(reg::operating_mode, static_cast<std::int64_t>(mode));
}

hal::Result<OperatingMode> Xl430::operating_mode() {
  SWARMLOC_TRY_ASSIGN(auto v, read(reg::operating_mode));
  if (!is_valid_operating_mode(v))
    return make_error(ErrorKind::protocol, "ID " + std::to_string(id_) +
                                               " reports operating mode " + std::to_string(v) +
                                               ", which an XL430 does not have");
  return static_cast<OperatingMode>(v);
}

hal::Status Xl430::set_goal_position_steps(std::int32_t steps) {
  SWARMLOC_TRY_ASSIGN(auto mode, operating_mode());
  if (mode == OperatingMode::position && (steps < 0 || steps >= kStepsPerRevolution))
    return make_error(ErrorKind::invalid_argument,
                      "goal_position " + std::to_string(steps) +
                          " is outside 0..4095 in position mode (use extended_position mode to "
                          "turn further)");
  return write(reg::goal_position, steps);
}

hal::Result<std::int32_t> Xl430::goal_position_steps() {
  SWARMLOC_TRY_ASSIGN(auto v, read(reg::goal_position));
  return static_cast<std::int32_t>(v);
}

hal::Result<std::int32_t> Xl430::present_position_steps() {
  SWARMLOC_TRY_ASSIGN(auto v, read(reg::present_position));
  return static_cast<std::int32_t>(v);
}

hal::Result<Feedback> Xl430::feedback() {
  auto rep = bus_.read(id_, kFeedbackAddress, kFeedbackLength);
  SWARMLOC_TRY(check_reply(rep, nullptr));
  return decode_feedback(rep->data, rep->alert());
}

hal::Status Xl430::set_goal_angle(double rad) {
  SWARMLOC_TRY_ASSIGN(auto mode, operating_mode());
  if (mode == OperatingMode::position)
    return write(reg::goal_position, angles_.to_position_steps(rad));
  if (mode == OperatingMode::extended_position) {
    SWARMLOC_TRY_ASSIGN(auto here, present_position_steps());
    return write(reg::goal_position, angles_.extended_goal_steps(rad, here));
  }
  return make_error(ErrorKind::invalid_argument,
                    "ID " + std::to_string(id_) + " is in " + std::string(to_string(mode)) +
                        " mode; a goal angle needs position or extended_position mode");
}

hal::Result<double> Xl430::present_angle() {
  SWARMLOC_TRY_ASSIGN(auto s, present_position_steps());
  return angles_.to_rad(s);
}

hal::Status Xl430::set_profile(std::uint32_t velocity, std::uint32_t acceleration) {
  SWARMLOC_TRY(write(reg::profile_acceleration, acceleration));
  return write(reg::profile_velocity, velocity);
}

hal::Status Xl430::set_position_pid(const PidGains& g) {
  // D, I, P are adjacent (80, 82, 84): one write keeps the three consistent.
  SWARMLOC_TRY(validate_write(reg::position_d_gain, g.d));
  SWARMLOC_TRY(validate_write(reg::position_i_gain, g.i));
  SWARMLOC_TRY(validate_write(reg::position_p_gain, g.p));
  std::vector<std::uint8_t> data;
  put_le(data, g.d, 2);
  put_le(data, g.i, 2);
  put_le(data, g.p, 2);
  return check_reply(bus_.write(id_, reg::position_d_gain.address, data), &reg::position_d_gain);
}

hal::Result<PidGains> Xl430::position_pid() {
  auto rep = bus_.read(id_, reg::position_d_gain.address, 6);
  SWARMLOC_TRY(check_reply(rep, &reg::position_d_gain));
  const auto& d = rep->data;
  return PidGains{static_cast<std::uint16_t>(get_le({d.data() + 4, 2})),
                  static_cast<std::uint16_t>(get_le({d.data() + 2, 2})),
                  static_cast<std::uint16_t>(get_le({d.data(), 2}))};
}

hal::Result<HardwareError> Xl430::hardware_error() {
  SWARMLOC_TRY_ASSIGN(auto v, read(reg::hardware_error_status));
  return HardwareError{static_cast<std::uint8_t>(v)};
}

hal::Status Xl430::reboot() {
  return check_reply(bus_.reboot(id_), nullptr);
}

hal::Status Xl430::clear_hardware_error(hal::Clock& clock, hal::Duration boot_timeout) {
  SWARMLOC_TRY(reboot());
  const auto until = clock.now() + boot_timeout;
  hal::Error last = make_error(ErrorKind::timeout, "no answer");
  while (clock.now() < until) {
    auto p = bus_.ping(id_);
    if (p) {
      alert_ = p->alert();
      if (!p->alert()) return {};
      return make_error(ErrorKind::protocol, "ID " + std::to_string(id_) +
                                                 " still reports a hardware error after reboot");
    }
    last = std::move(p).error();
    clock.sleep_for(std::chrono::milliseconds(10));
  }
  return make_error(ErrorKind::timeout, "ID " + std::to_string(id_) + " did not come back within " +
                                            std::to_string(boot_timeout.count() / 1'000'000) +
                                            " ms of a reboot: " + last.message);
}

}  // namespace swarmloc::dxl
