#include "swarmloc/dynamixel/control_table.hpp"

#include <algorithm>
#include <cstdio>
#include <deque>
#include <utility>
#include <vector>

#include "swarmloc/dynamixel/protocol.hpp"

namespace swarmloc::dxl {

namespace {

struct Table {
  std::deque<std::string> names;  // storage for the generated indirect names
  std::vector<Register> items;

  Table() {
    items = {reg::model_number,
             reg::model_information,
             reg::firmware_version,
             reg::id,
             reg::baud_rate,
             reg::return_delay_time,
             reg::drive_mode,
             reg::operating_mode,
             reg::secondary_id,
             reg::protocol_type,
             reg::homing_offset,
             reg::moving_threshold,
             reg::temperature_limit,
             reg::max_voltage_limit,
             reg::min_voltage_limit,
             reg::pwm_limit,
             reg::velocity_limit,
             reg::max_position_limit,
             reg::min_position_limit,
             reg::startup_configuration,
             reg::shutdown,
             reg::torque_enable,
             reg::led,
             reg::status_return_level,
             reg::registered_instruction,
             reg::hardware_error_status,
             reg::velocity_i_gain,
             reg::velocity_p_gain,
             reg::position_d_gain,
             reg::position_i_gain,
             reg::position_p_gain,
             reg::feedforward_2nd_gain,
             reg::feedforward_1st_gain,
             reg::bus_watchdog,
             reg::goal_pwm,
             reg::goal_velocity,
             reg::profile_acceleration,
             reg::profile_velocity,
             reg::goal_position,
             reg::realtime_tick,
             reg::moving,
             reg::moving_status,
             reg::present_pwm,
             reg::present_load,
             reg::present_velocity,
             reg::present_position,
             reg::velocity_trajectory,
             reg::position_trajectory,
             reg::present_input_voltage,
             reg::present_temperature,
             reg::backup_ready};
    // Indirect Address n points at Indirect Data n by default (e-manual "Indirect Address").
    for (int n = 1; n <= 56; ++n) {
      const bool low = n <= 28;
      const auto addr = static_cast<std::uint16_t>(low ? 168 + 2 * (n - 1) : 578 + 2 * (n - 29));
      const auto data = static_cast<std::uint16_t>(low ? 224 + (n - 1) : 634 + (n - 29));
      names.push_back("indirect_address_" + std::to_string(n));
      items.push_back(
          Register{names.back(), addr, 2, Access::read_write, false, 64, 661, data, 1, ""});
      names.push_back("indirect_data_" + std::to_string(n));
      items.push_back(Register{names.back(), data, 1, Access::read_write, false, 0, 255, 0, 1, ""});
    }
    std::sort(items.begin(), items.end(),
              [](const Register& a, const Register& b) { return a.address < b.address; });
  }
};

const Table& table() {
  static const Table t;
  return t;
}

}  // namespace

std::span<const Register> xl430_control_table() {
  return table().items;
}

const Register* find_register(std::string_view name) noexcept {
  for (const auto& r : table().items)
    if (r.name == name) return &r;
  return nullptr;
}

const Register* find_register_at(std::uint16_t address) noexcept {
  for (const auto& r : table().items)
    if (r.address == address) return &r;
  return nullptr;
}

std::optional<std::int64_t> item_value(const Register& r, std::span<const std::uint8_t> block,
                                       std::uint16_t block_address) noexcept {
  if (r.address < block_address || r.end() > block_address + block.size()) return std::nullopt;
  const auto bytes = block.subspan(r.address - block_address, r.size);
  return r.is_signed ? get_le_signed(bytes) : static_cast<std::int64_t>(get_le(bytes));
}

bool has_physical_unit(const Register& r) noexcept {
  return !r.unit_name.empty() && r.unit_name != "code" && r.unit_name != "mode" &&
         r.unit_name != "bits";
}

namespace {

// Names of set bits, "a, b" ("none" for 0), from a table of {bit, name}.
std::string bit_names(std::int64_t value,
                      std::span<const std::pair<std::uint8_t, const char*>> bits) {
  std::string s;
  for (const auto& [bit, name] : bits)
    if (value & bit) s += (s.empty() ? "" : ", ") + std::string(name);
  return s.empty() ? "none" : s;
}

}  // namespace

std::string meaning(const Register& r, std::int64_t v) {
  // Shutdown (63) shares Hardware Error Status's bit layout (e-manual "Shutdown").
  static constexpr std::pair<std::uint8_t, const char*> kErrorBits[] = {
      {hw_error::input_voltage, "input voltage"},
      {hw_error::overheating, "overheating"},
      {hw_error::motor_encoder, "motor encoder"},
      {hw_error::electrical_shock, "electrical shock"},
      {hw_error::overload, "overload"}};
  // Drive Mode (10): bit 0 direction, bit 2 profile, bit 3 torque on by goal update.
  static constexpr std::pair<std::uint8_t, const char*> kDriveBits[] = {
      {0x01, "reverse"}, {0x04, "time-based profile"}, {0x08, "torque on by goal update"}};
  switch (r.address) {
    case reg::model_number.address:
      return v == reg::model_number.initial ? "XL430-W250" : "not an XL430-W250";
    case reg::baud_rate.address:
      if (auto b = baud_from_code(static_cast<std::uint8_t>(v)); b && v >= 0)
        return std::to_string(*b) + " baud";
      return "not an X-series baud code";
    case reg::drive_mode.address:
      return bit_names(v, kDriveBits);
    case reg::operating_mode.address:
      return is_valid_operating_mode(v) ? std::string(to_string(static_cast<OperatingMode>(v)))
                                        : "not an XL430 mode";
    case reg::secondary_id.address:
      return v > kMaxId ? "disabled" : "";
    case reg::protocol_type.address:
      return v == 1 ? "Protocol 1.0" : v == 2 ? "Protocol 2.0" : "";
    case reg::shutdown.address:
      return "torque off on: " + bit_names(v, kErrorBits);
    case reg::torque_enable.address:
      return v ? "on (EEPROM locked)" : "off";
    case reg::status_return_level.address:
      return v == 0 ? "ping only" : v == 1 ? "ping and read" : "every instruction";
    case reg::hardware_error_status.address:
      return HardwareError{static_cast<std::uint8_t>(v)}.describe();
    case reg::bus_watchdog.address:
      return v == 0 ? "off" : v < 0 ? "expired (write 0 to clear)" : "";
    default:
      return "";
  }
}

hal::Status validate_write(const Register& r, std::int64_t value) {
  if (!r.writable())
    return hal::make_error(
        hal::ErrorKind::invalid_argument,
        std::string(r.name) + " (address " + std::to_string(r.address) + ") is read-only");
  if (value < r.min || value > r.max)
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           std::string(r.name) + " = " + std::to_string(value) + " is outside " +
                               std::to_string(r.min) + ".." + std::to_string(r.max));
  if (r.address == reg::operating_mode.address) {
    if (!is_valid_operating_mode(value))
      return hal::make_error(hal::ErrorKind::invalid_argument,
                             "operating_mode = " + std::to_string(value) +
                                 " is not an XL430 mode (1 velocity, 3 position, 4 extended "
                                 "position, 16 PWM)");
  }
  return {};
}

std::string_view to_string(OperatingMode m) noexcept {
  switch (m) {
    case OperatingMode::velocity:
      return "velocity";
    case OperatingMode::position:
      return "position";
    case OperatingMode::extended_position:
      return "extended_position";
    case OperatingMode::pwm:
      return "pwm";
  }
  return "unknown";
}

bool is_valid_operating_mode(std::int64_t v) noexcept {
  return v == 1 || v == 3 || v == 4 || v == 16;
}

std::string HardwareError::describe() const {
  if (bits == 0) return "none";
  struct Bit {
    std::uint8_t bit;
    const char* text;
  };
  static constexpr Bit kBits[] = {
      {hw_error::input_voltage, "input voltage (0x01): supply outside Min/Max Voltage Limit"},
      {hw_error::overheating, "overheating (0x04): internal temperature above Temperature Limit"},
      {hw_error::motor_encoder, "motor encoder (0x08): the encoder does not work"},
      {hw_error::electrical_shock, "electrical shock (0x10): electrical circuit failure"},
      {hw_error::overload, "overload (0x20): sustained load above the maximum output"},
  };
  std::string s;
  std::uint8_t known = 0;
  for (const auto& b : kBits) {
    known |= b.bit;
    if (!has(b.bit)) continue;
    if (!s.empty()) s += "; ";
    s += b.text;
  }
  if (bits & ~known) {
    if (!s.empty()) s += "; ";
    s += "undefined bits 0x" + [](unsigned v) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "%02X", v);
      return std::string(buf);
    }(bits & ~known);
  }
  return s + " (stays set until REBOOT)";
}

}  // namespace swarmloc::dxl
