// A single GPIO output line (the LIDAR-Lite POWER_EN line).
#pragma once

#include <string>

#include "swarmloc/hal/result.hpp"

namespace swarmloc::hal {

class GpioLine {
 public:
  virtual ~GpioLine() = default;
  // Drives the line to its logical value (active-low lines are inverted by the backend).
  virtual Status set_active(bool active) = 0;
  // Stops driving the line (input / high impedance): an external or internal pull decides
  // the level. For the LIDAR-Lite, releasing POWER_EN powers the sensor (internal pull-up).
  virtual Status release() = 0;
  [[nodiscard]] virtual std::string describe() const = 0;
};

}  // namespace swarmloc::hal
