// The XL430 driver as the controller's HeadServo (devices/dynamixel's Xl430 already speaks in
// encoder steps; this only adapts the interface). Here, not in core/control, so that the
// controller knows only the HeadServo interface and never links the Dynamixel driver.
#pragma once

#include "swarmloc/control/head_servo.hpp"
#include "swarmloc/dynamixel/xl430.hpp"

namespace swarmloc::runtime {

class Xl430HeadServo final : public control::HeadServo {
 public:
  explicit Xl430HeadServo(dxl::Xl430& servo) : servo_(servo) {}
  hal::Result<std::int32_t> present_position_steps() override {
    return servo_.present_position_steps();
  }
  hal::Status set_goal_position_steps(std::int32_t steps) override {
    return servo_.set_goal_position_steps(steps);
  }

 private:
  dxl::Xl430& servo_;
};

}  // namespace swarmloc::runtime
