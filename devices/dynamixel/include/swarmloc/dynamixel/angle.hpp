// Encoder steps <-> bearing angle (thesis §3.2.3 and §3.4.2.2): 4096 steps per revolution,
// theta_rad = pi/2048 * (steps - zero_step), wrapped to [-pi, pi). The zero step is measured
// per unit (2037 for Sensor 1 and 2052 for Sensor 2 in the thesis); 2048 by default.
//
// Position mode (Operating Mode 3): the goal is limited to 0..4095, so the head cannot turn
// without end. When a goal lies across the 4095/0 endpoint, the servo does not take the short
// way: it turns back the long way round to the other endpoint at speed and continues from
// there (§3.2.3). That keeps the camera cable from winding up; `crosses_endpoint` tells the
// caller when a move will do it. Extended position mode (4) turns continuously: use
// `extended_goal_steps`, which picks the multi-turn goal nearest to the present position.
#pragma once

#include <cstdint>
#include <numbers>

#include "swarmloc/hal/units.hpp"

namespace swarmloc::dxl {

inline constexpr std::int32_t kStepsPerRevolution = 4096;
inline constexpr std::int32_t kDefaultZeroStep = 2048;
inline constexpr double kRadPerStep = std::numbers::pi / 2048.0;

// Wraps to [-pi, pi) (the one definition, hal/units.hpp).
using hal::wrap_angle;
// a - b on the circle, in [-pi, pi).
double angle_difference(double a, double b) noexcept;

class AngleMap {
 public:
  constexpr AngleMap() = default;
  explicit constexpr AngleMap(std::int32_t zero_step) : zero_step_(zero_step) {}
  [[nodiscard]] constexpr std::int32_t zero_step() const noexcept { return zero_step_; }

  // Bearing of an encoder reading (any multi-turn value), wrapped to [-pi, pi).
  [[nodiscard]] double to_rad(std::int64_t steps) const noexcept;
  // Unwrapped angle of a multi-turn reading (extended position mode).
  [[nodiscard]] double to_unwrapped_rad(std::int64_t steps) const noexcept;
  // Goal Position in 0..4095 for a bearing (position mode), rounded to the nearest step.
  [[nodiscard]] std::int32_t to_position_steps(double rad) const noexcept;
  // Multi-turn goal for a bearing, the one nearest to `present_steps` (extended mode).
  [[nodiscard]] std::int64_t extended_goal_steps(double rad,
                                                 std::int64_t present_steps) const noexcept;
  // Steps to add to a reading to turn by `delta_rad` (the tracking controller's update).
  [[nodiscard]] static std::int32_t steps_for(double delta_rad) noexcept;

 private:
  std::int32_t zero_step_ = kDefaultZeroStep;
};

// True when moving from `from` to `to` in position mode (both 0..4095) goes the long way
// round, i.e. the short way would pass the 4095/0 endpoint.
bool crosses_endpoint(std::int32_t from, std::int32_t to) noexcept;

}  // namespace swarmloc::dxl
