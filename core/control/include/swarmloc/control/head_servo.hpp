// The servo that turns the sensor head, as the controller sees it: position control in encoder
// steps (XL430-W250: 4096 steps per revolution, 2048 = 0 rad, thesis §3.2.3). The Dynamixel
// driver (devices/dynamixel, Xl430) has exactly these two calls; an adapter wraps it.
#pragma once

#include <cstdint>

#include "swarmloc/dynamixel/angle.hpp"
#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/result.hpp"
#include "swarmloc/sensing/measurement_buffer.hpp"

namespace swarmloc::control {

using hal::Duration;
using hal::TimePoint;
using sensing::BufferConfig;
using sensing::Lookup;
using sensing::MeasurementBuffer;
using sensing::NoData;

inline constexpr int kStepsPerRev = dxl::kStepsPerRevolution;

class HeadServo {
 public:
  virtual ~HeadServo() = default;
  virtual hal::Result<std::int32_t> present_position_steps() = 0;
  virtual hal::Status set_goal_position_steps(std::int32_t steps) = 0;
};

// Reads the encoder once and stores it in `encoder` at the clock's time (the runtime calls
// this at the servo's 100 Hz feedback rate).
hal::Status sample_encoder(HeadServo& servo, MeasurementBuffer& encoder, const hal::Clock& clock);

}  // namespace swarmloc::control
