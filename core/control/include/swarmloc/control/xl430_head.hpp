// The XL430 driver as the controller's HeadServo (devices/dynamixel's Xl430 already speaks in
// encoder steps; this only adapts the interface).
#pragma once

#include "swarmloc/control/head_servo.hpp"
#include "swarmloc/dynamixel/xl430.hpp"

namespace swarmloc::control {

class Xl430HeadServo final : public HeadServo {
 public:
  explicit Xl430HeadServo(dxl::Xl430& servo) : servo_(servo) {}
  hal::Result<std::int32_t> present_position_steps() override { return servo_.present_position_steps(); }
  hal::Status set_goal_position_steps(std::int32_t steps) override { return servo_.set_goal_position_steps(steps); }

 private:
  dxl::Xl430& servo_;
};

}  // namespace swarmloc::control
