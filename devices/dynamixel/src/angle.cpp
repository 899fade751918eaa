#include "swarmloc/dynamixel/angle.hpp"

#include <cmath>

namespace swarmloc::dxl {

namespace {

std::int64_t floor_mod(std::int64_t a, std::int64_t m) {
  const std::int64_t r = a % m;
  return r < 0 ? r + m : r;
}
}  // namespace

double angle_difference(double a, double b) noexcept {
  return wrap_angle(a - b);
}

double AngleMap::to_rad(std::int64_t steps) const noexcept {
  // Wrap in integer steps first so a multi-turn reading loses no precision.
  std::int64_t d = floor_mod(steps - zero_step_ + kStepsPerRevolution / 2, kStepsPerRevolution);
  return static_cast<double>(d - kStepsPerRevolution / 2) * kRadPerStep;
}

double AngleMap::to_unwrapped_rad(std::int64_t steps) const noexcept {
  return static_cast<double>(steps - zero_step_) * kRadPerStep;
}

std::int32_t AngleMap::to_position_steps(double rad) const noexcept {
  const auto offset = static_cast<std::int64_t>(std::llround(wrap_angle(rad) / kRadPerStep));
  return static_cast<std::int32_t>(floor_mod(zero_step_ + offset, kStepsPerRevolution));
}

std::int64_t AngleMap::extended_goal_steps(double rad, std::int64_t present_steps) const noexcept {
  const double here = to_rad(present_steps);
  const auto delta =
      static_cast<std::int64_t>(std::llround(angle_difference(rad, here) / kRadPerStep));
  return present_steps + delta;
}

std::int32_t AngleMap::steps_for(double delta_rad) noexcept {
  return static_cast<std::int32_t>(std::llround(delta_rad / kRadPerStep));
}

bool crosses_endpoint(std::int32_t from, std::int32_t to) noexcept {
  const std::int32_t direct = to - from;  // what the servo travels in position mode
  return direct > kStepsPerRevolution / 2 || direct < -kStepsPerRevolution / 2;
}

}  // namespace swarmloc::dxl
