// libgpiod v1.6 backend of GpioLine (Debian 12 ships 1.6; the v2 API is different).
// The line is requested as an input at open, so opening changes nothing on the wire; the
// first set_active() turns it into a driven output, release() hands it back to the pull
// (gpiod_line_release, then requested as input again so nobody else can take it meanwhile).
#pragma once

#include <memory>
#include <string>

#include "swarmloc/hal/gpio.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::hal::sys {

// `chip` is anything gpiod_chip_open_lookup takes: "gpiochip0", "/dev/gpiochip0", a chip label
// ("tegra-gpio") or a number ("0"). Errors: not_found (no such chip), invalid_argument (offset
// beyond the chip), busy (line held by another consumer, named), io/EACCES (group gpio).
Result<std::unique_ptr<GpioLine>> open_gpio_line(const std::string& chip, unsigned offset,
                                                 const std::string& consumer = "swarmloc",
                                                 bool active_low = false);

// ---- The seam: the libgpiod calls on one line, so the direction state machine is tested
// without a gpiochip. Values are logical (active-low inversion is done by libgpiod). ----
class GpiodLineKernel {
 public:
  virtual ~GpiodLineKernel() = default;
  virtual Status request_input() = 0;                 // gpiod_line_request_input_flags
  virtual Status request_output(bool active) = 0;     // gpiod_line_request_output_flags
  virtual Status set_value(bool active) = 0;          // gpiod_line_set_value
  virtual void release() = 0;                         // gpiod_line_release
  [[nodiscard]] virtual std::string name() const = 0; // "gpiochip0 line 17 (active-low)"
};

// The backend over any seam; requests the line as input (undriven) before returning.
Result<std::unique_ptr<GpioLine>> make_gpiod_line(std::unique_ptr<GpiodLineKernel> kernel);

}  // namespace swarmloc::hal::sys
