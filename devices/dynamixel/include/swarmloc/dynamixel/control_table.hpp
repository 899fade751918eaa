// XL430-W250-T control table (ROBOTIS e-manual "XL430-W250", FW 45+): every item with its
// address, size, access, range, default and unit. EEPROM = addresses 0..63, writable only
// while Torque Enable (64) = 0; RAM = 64 and up.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "swarmloc/hal/result.hpp"

namespace swarmloc::dxl {

enum class Access : std::uint8_t { read_only, read_write };
enum class Area : std::uint8_t { eeprom, ram };

struct Register {
  std::string_view name;  // snake_case, as used on the command line ("present_position")
  std::uint16_t address;
  std::uint8_t size;  // bytes: 1, 2 or 4
  Access access;
  bool is_signed;
  std::int64_t min;  // valid range of a write (widest over operating modes)
  std::int64_t max;
  std::int64_t initial;  // factory value (what the simulator starts with)
  double unit;           // physical value of one count, in `unit_name`
  std::string_view unit_name;

  [[nodiscard]] constexpr Area area() const noexcept {
    return address < 64 ? Area::eeprom : Area::ram;
  }
  [[nodiscard]] constexpr bool writable() const noexcept { return access == Access::read_write; }
  [[nodiscard]] constexpr std::uint16_t end() const noexcept { return address + size; }
};

namespace reg {
// clang-format off
//                               name                     addr sz access                signed   min       max       init   unit      unit name
inline constexpr Register model_number          {"model_number",           0, 2, Access::read_only,  false, 0, 65535, 1060, 1, ""};
inline constexpr Register model_information     {"model_information",      2, 4, Access::read_only,  false, 0, 0xFFFFFFFF, 0, 1, ""};
inline constexpr Register firmware_version      {"firmware_version",       6, 1, Access::read_only,  false, 0, 255, 46, 1, ""};
inline constexpr Register id                    {"id",                     7, 1, Access::read_write, false, 0, 252, 1, 1, ""};
inline constexpr Register baud_rate             {"baud_rate",              8, 1, Access::read_write, false, 0, 7, 1, 1, "code"};
inline constexpr Register return_delay_time     {"return_delay_time",      9, 1, Access::read_write, false, 0, 254, 250, 2, "us"};
inline constexpr Register drive_mode            {"drive_mode",            10, 1, Access::read_write, false, 0, 13, 0, 1, "bits"};
inline constexpr Register operating_mode        {"operating_mode",        11, 1, Access::read_write, false, 1, 16, 3, 1, "mode"};
inline constexpr Register secondary_id          {"secondary_id",          12, 1, Access::read_write, false, 0, 255, 255, 1, ""};
inline constexpr Register protocol_type         {"protocol_type",         13, 1, Access::read_write, false, 1, 2, 2, 1, ""};
inline constexpr Register homing_offset         {"homing_offset",         20, 4, Access::read_write, true, -1044479, 1044479, 0, 1, "pulse"};
inline constexpr Register moving_threshold      {"moving_threshold",      24, 4, Access::read_write, false, 0, 1023, 10, 0.229, "rpm"};
inline constexpr Register temperature_limit     {"temperature_limit",     31, 1, Access::read_write, false, 0, 100, 72, 1, "degC"};
inline constexpr Register max_voltage_limit     {"max_voltage_limit",     32, 2, Access::read_write, false, 60, 140, 140, 0.1, "V"};
inline constexpr Register min_voltage_limit     {"min_voltage_limit",     34, 2, Access::read_write, false, 60, 140, 60, 0.1, "V"};
inline constexpr Register pwm_limit             {"pwm_limit",             36, 2, Access::read_write, false, 0, 885, 885, 0.113, "%"};
inline constexpr Register velocity_limit        {"velocity_limit",        44, 4, Access::read_write, false, 0, 1023, 265, 0.229, "rpm"};
inline constexpr Register max_position_limit    {"max_position_limit",    48, 4, Access::read_write, false, 0, 4095, 4095, 1, "pulse"};
inline constexpr Register min_position_limit    {"min_position_limit",    52, 4, Access::read_write, false, 0, 4095, 0, 1, "pulse"};
inline constexpr Register startup_configuration {"startup_configuration", 60, 1, Access::read_write, false, 0, 3, 0, 1, "bits"};
inline constexpr Register shutdown              {"shutdown",              63, 1, Access::read_write, false, 0, 255, 52, 1, "bits"};
inline constexpr Register torque_enable         {"torque_enable",         64, 1, Access::read_write, false, 0, 1, 0, 1, ""};
inline constexpr Register led                   {"led",                   65, 1, Access::read_write, false, 0, 1, 0, 1, ""};
inline constexpr Register status_return_level   {"status_return_level",   68, 1, Access::read_write, false, 0, 2, 2, 1, ""};
inline constexpr Register registered_instruction{"registered_instruction",69, 1, Access::read_only,  false, 0, 1, 0, 1, ""};
inline constexpr Register hardware_error_status {"hardware_error_status", 70, 1, Access::read_only,  false, 0, 255, 0, 1, "bits"};
inline constexpr Register velocity_i_gain       {"velocity_i_gain",       76, 2, Access::read_write, false, 0, 16383, 1000, 1, ""};
inline constexpr Register velocity_p_gain       {"velocity_p_gain",       78, 2, Access::read_write, false, 0, 16383, 100, 1, ""};
inline constexpr Register position_d_gain       {"position_d_gain",       80, 2, Access::read_write, false, 0, 16383, 4000, 1, ""};
inline constexpr Register position_i_gain       {"position_i_gain",       82, 2, Access::read_write, false, 0, 16383, 0, 1, ""};
inline constexpr Register position_p_gain       {"position_p_gain",       84, 2, Access::read_write, false, 0, 16383, 640, 1, ""};
inline constexpr Register feedforward_2nd_gain  {"feedforward_2nd_gain",  88, 2, Access::read_write, false, 0, 16383, 0, 1, ""};
inline constexpr Register feedforward_1st_gain  {"feedforward_1st_gain",  90, 2, Access::read_write, false, 0, 16383, 0, 1, ""};
// Reads -1 after a watchdog timeout; writing 0 clears it.
inline constexpr Register bus_watchdog          {"bus_watchdog",          98, 1, Access::read_write, true, 0, 127, 0, 20, "ms"};
inline constexpr Register goal_pwm              {"goal_pwm",             100, 2, Access::read_write, true, -885, 885, 885, 0.113, "%"};
inline constexpr Register goal_velocity         {"goal_velocity",        104, 4, Access::read_write, true, -1023, 1023, 0, 0.229, "rpm"};
inline constexpr Register profile_acceleration  {"profile_acceleration", 108, 4, Access::read_write, false, 0, 32767, 0, 214.577, "rev/min^2"};
inline constexpr Register profile_velocity      {"profile_velocity",     112, 4, Access::read_write, false, 0, 32767, 0, 0.229, "rpm"};
// 0..4095 in position mode, +-1,048,575 in extended position mode.
inline constexpr Register goal_position         {"goal_position",        116, 4, Access::read_write, true, -1048575, 1048575, 2048, 1, "pulse"};
inline constexpr Register realtime_tick         {"realtime_tick",        120, 2, Access::read_only,  false, 0, 32767, 0, 1, "ms"};
inline constexpr Register moving                {"moving",               122, 1, Access::read_only,  false, 0, 1, 0, 1, ""};
inline constexpr Register moving_status         {"moving_status",        123, 1, Access::read_only,  false, 0, 255, 0, 1, "bits"};
inline constexpr Register present_pwm           {"present_pwm",          124, 2, Access::read_only,  true, -885, 885, 0, 0.113, "%"};
inline constexpr Register present_load          {"present_load",         126, 2, Access::read_only,  true, -1000, 1000, 0, 0.1, "%"};
inline constexpr Register present_velocity      {"present_velocity",     128, 4, Access::read_only,  true, INT32_MIN, INT32_MAX, 0, 0.229, "rpm"};
inline constexpr Register present_position      {"present_position",     132, 4, Access::read_only,  true, INT32_MIN, INT32_MAX, 2048, 1, "pulse"};
inline constexpr Register velocity_trajectory   {"velocity_trajectory",  136, 4, Access::read_only,  true, INT32_MIN, INT32_MAX, 0, 0.229, "rpm"};
inline constexpr Register position_trajectory   {"position_trajectory",  140, 4, Access::read_only,  true, INT32_MIN, INT32_MAX, 2048, 1, "pulse"};
inline constexpr Register present_input_voltage {"present_input_voltage",144, 2, Access::read_only,  false, 0, 65535, 120, 0.1, "V"};
inline constexpr Register present_temperature   {"present_temperature",  146, 1, Access::read_only,  false, 0, 255, 30, 1, "degC"};
inline constexpr Register backup_ready          {"backup_ready",         147, 1, Access::read_only,  false, 0, 1, 0, 1, ""};
// clang-format on
}  // namespace reg

// Every item of the table in address order, including Indirect Address 1..56
// ("indirect_address_1", 168.., 578..) and Indirect Data 1..56 ("indirect_data_1", 224.., 634..).
std::span<const Register> xl430_control_table();
// Highest address + 1 of the table (662).
inline constexpr std::uint16_t kControlTableSize = 662;

const Register* find_register(std::string_view name) noexcept;
// The item that starts at `address`, or nullptr.
const Register* find_register_at(std::uint16_t address) noexcept;

// The item's value inside `block`, the bytes of one read starting at `block_address`
// (sign-extended for signed items); nullopt when the block does not cover the item.
std::optional<std::int64_t> item_value(const Register& r, std::span<const std::uint8_t> block,
                                       std::uint16_t block_address) noexcept;
// True when `unit_name` is a physical unit (value x unit means something: rpm, V, ms, ...);
// false for plain numbers, codes, modes and bit fields.
bool has_physical_unit(const Register& r) noexcept;
// What a value means for the items whose numbers are codes (e-manual): "57600 baud",
// "position", the hardware error bits, ...; "" for every other item.
std::string meaning(const Register& r, std::int64_t value);

// Checks a value against the item's access and range; the error names the item.
hal::Status validate_write(const Register& r, std::int64_t value);

// Operating Mode (11) values the XL430 supports (no current modes).
enum class OperatingMode : std::uint8_t {
  velocity = 1,
  position = 3,
  extended_position = 4,
  pwm = 16,
};
std::string_view to_string(OperatingMode m) noexcept;
bool is_valid_operating_mode(std::int64_t v) noexcept;

// Hardware Error Status (70) / Shutdown (63) bits, X series.
namespace hw_error {
inline constexpr std::uint8_t input_voltage = 0x01;
inline constexpr std::uint8_t overheating = 0x04;
inline constexpr std::uint8_t motor_encoder = 0x08;
inline constexpr std::uint8_t electrical_shock = 0x10;
inline constexpr std::uint8_t overload = 0x20;
}  // namespace hw_error

struct HardwareError {
  std::uint8_t bits = 0;
  [[nodiscard]] bool any() const noexcept { return bits != 0; }
  [[nodiscard]] bool has(std::uint8_t bit) const noexcept { return (bits & bit) != 0; }
  // "overload (0x20): persistent load above the maximum output; ..." or "none".
  [[nodiscard]] std::string describe() const;
};

}  // namespace swarmloc::dxl
