// One XL430-W250-T on a Protocol 2.0 bus: typed access to its control table, the EEPROM lock,
// operating modes, motion, gains, hardware errors and the bearing angle.
#pragma once

#include <cstdint>
#include <string_view>

#include "swarmloc/dynamixel/angle.hpp"
#include "swarmloc/dynamixel/bus.hpp"
#include "swarmloc/dynamixel/control_table.hpp"

namespace swarmloc::dxl {

struct PidGains {
  std::uint16_t p = 0;
  std::uint16_t i = 0;
  std::uint16_t d = 0;
};

// Present state read in one transaction (addresses 126..146).
struct Feedback {
  std::int16_t load = 0;            // 0.1 %
  std::int32_t velocity = 0;        // 0.229 rpm
  std::int32_t position = 0;        // steps
  std::uint16_t input_voltage = 0;  // 0.1 V
  std::uint8_t temperature = 0;     // degC
  bool alert = false;
};
inline constexpr std::uint16_t kFeedbackAddress = 126;
inline constexpr std::uint16_t kFeedbackLength = 21;
Feedback decode_feedback(std::span<const std::uint8_t> data, bool alert);

class Xl430 {
 public:
  static constexpr std::uint16_t kModelNumber = 1060;

  Xl430(Bus& bus, std::uint8_t id, AngleMap angles = {});

  [[nodiscard]] std::uint8_t id() const noexcept { return id_; }
  [[nodiscard]] const AngleMap& angles() const noexcept { return angles_; }
  // Alert bit of the last status packet: the servo reports a hardware error.
  [[nodiscard]] bool alert() const noexcept { return alert_; }
  // Error number of the last status packet (none when it was accepted), for tools that
  // report the servo's own code.
  [[nodiscard]] ServoError last_servo_error() const noexcept { return last_error_; }

  // Pings and checks the model number.
  hal::Result<PingInfo> probe();

  // Any control-table item, by descriptor or name. Reads sign-extend signed items. Writes
  // check access and range first, and refuse EEPROM items while torque is on (the servo would
  // answer Access Error).
  hal::Result<std::int64_t> read(const Register& r);
  hal::Status write(const Register& r, std::int64_t value);
  hal::Result<std::int64_t> get(std::string_view name);
  hal::Status set(std::string_view name, std::int64_t value);

  hal::Status set_torque(bool on);
  hal::Result<bool> torque_enabled();
  // Changing the mode resets gains and profile on the servo (e-manual "Operating Mode").
  hal::Status set_operating_mode(OperatingMode mode);
  hal::Result<OperatingMode> operating_mode();

  hal::Status set_goal_position_steps(std::int32_t steps);
  hal::Result<std::int32_t> goal_position_steps();
  hal::Result<std::int32_t> present_position_steps();
  hal::Result<Feedback> feedback();

  // Bearing goal: nearest step in position mode, nearest multi-turn goal in extended mode.
  hal::Status set_goal_angle(double rad);
  hal::Result<double> present_angle();

  // Profile Velocity (0.229 rpm) and Profile Acceleration (214.577 rev/min^2); 0 = unlimited.
  hal::Status set_profile(std::uint32_t velocity, std::uint32_t acceleration);
  hal::Status set_position_pid(const PidGains& gains);
  hal::Result<PidGains> position_pid();

  hal::Result<HardwareError> hardware_error();
  hal::Status reboot();
  // Reboot (the only way to clear a shutdown) and wait until the servo answers again.
  hal::Status clear_hardware_error(hal::Clock& clock,
                                   hal::Duration boot_timeout = std::chrono::seconds(2));

 private:
  hal::Status check_reply(const hal::Result<Reply>& r, const Register* item);

  Bus& bus_;
  std::uint8_t id_;
  AngleMap angles_;
  bool alert_ = false;
  ServoError last_error_ = ServoError::none;
};

}  // namespace swarmloc::dxl
