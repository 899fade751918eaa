// libgpiod v1.6 backend of GpioLine (Debian 12 ships 1.6; the v2 API is different).
//
// What the kernel does with a line (drivers/gpio/gpiolib-cdev.c, gpiolib.c):
// * a request with no direction flag ("as is") leaves the pin's direction and level alone;
//   an input request stops driving it (the pull decides), an output request drives the
//   given initial value from the first moment;
// * releasing a request (gpiod_line_release, closing the chip, the process exiting) changes
//   neither direction nor level (gpiod_free_commit only clears flags; a pinctrl driver's
//   free hook may still mux the pin away on some SoCs);
// * libgpiod >= 1.5 with kernel >= 5.5 changes a held line's direction and value in place
//   (gpiod_line_set_config, GPIOHANDLE_SET_CONFIG_IOCTL), so a direction change never
//   releases the line, which would leave a window for another consumer.
// So open_gpio_line never requests an input: it requests the line as it is, or as an
// output at the level the caller asks for, and the destructor leaves the level where it is,
// so a restarted process does not glitch POWER_EN.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "swarmloc/hal/gpio.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::hal::sys {

// The level a line takes when it is opened. Logical (after active-low inversion).
enum class GpioStart : std::uint8_t {
  as_is,     // keep the direction and level the line has (e.g. from a previous run)
  inactive,  // drive the inactive level from the request on
  active,    // drive the active level from the request on
};

// `chip` is what gpiod_chip_open_lookup takes: "gpiochip0", "/dev/gpiochip0", a chip label
// ("tegra-gpio") or a number ("0"), but a label is looked up by find_gpio_chip, not libgpiod
// (see there). Errors: not_found (no such chip; for a label, naming the chips that could not
// be read and why), invalid_argument (offset beyond the chip), busy (line held by another
// consumer, named), io/EACCES (group gpio).
Result<std::unique_ptr<GpioLine>> open_gpio_line(const std::string& chip, unsigned offset,
                                                 const std::string& consumer = "swarmloc",
                                                 bool active_low = false,
                                                 GpioStart start = GpioStart::as_is);

// ---- The chip scan behind a lookup by label. libgpiod 1.6's gpiod_chip_open_by_label walks
// the chips with gpiod_chip_iter_new, which opens every /dev/gpiochip* up front and gives up
// on the first one it cannot open (EACCES on one chip): the label is then "not found", and
// gpiod_chip_open_lookup goes on to try the label as a device name. So the chips are scanned
// here, one at a time, and the ones that could not be read are kept for the error. ----
class GpioChipDirectory {
 public:
  virtual ~GpioChipDirectory() = default;
  [[nodiscard]] virtual std::vector<std::string> chip_paths() const = 0;  // /dev/gpiochipN, by N
  // The chip's label (gpiod_chip_open + gpiod_chip_label), or the errno of the failed open.
  [[nodiscard]] virtual Result<std::string> label(const std::string& path) const = 0;
};
// /dev and libgpiod.
const GpioChipDirectory& kernel_gpio_chips();

// The device node `chip` names: a number N is /dev/gpiochipN, a path is itself, "gpiochipN" is
// /dev/gpiochipN when that node exists; anything else is a label, matched against every chip.
Result<std::string> find_gpio_chip(const std::string& chip,
                                   const GpioChipDirectory& chips = kernel_gpio_chips());

// ---- The seam: the libgpiod calls on one line, so the request and direction sequence is
// tested without a gpiochip. Values are logical (active-low inversion is done by libgpiod).
// The request ends when the object is destroyed (gpiod_chip_close), which leaves the pin as
// it is. ----
class GpiodLineKernel {
 public:
  virtual ~GpiodLineKernel() = default;
  virtual Status request_as_is() = 0;                  // gpiod_line_request, DIRECTION_AS_IS
  virtual Status request_output(bool active) = 0;      // gpiod_line_request_output_flags
  virtual Status set_value(bool active) = 0;           // gpiod_line_set_value
  virtual Status set_input() = 0;                      // gpiod_line_set_config, DIRECTION_INPUT
  virtual Status set_output(bool active) = 0;          // gpiod_line_set_config, DIRECTION_OUTPUT
  [[nodiscard]] virtual bool is_output() const = 0;    // gpiod_line_direction of the held line
  [[nodiscard]] virtual std::string name() const = 0;  // "gpiochip0 line 17 (active-low)"
};

// The backend over any seam; requests the line as `start` says before returning.
Result<std::unique_ptr<GpioLine>> make_gpiod_line(std::unique_ptr<GpiodLineKernel> kernel,
                                                  GpioStart start = GpioStart::as_is);

}  // namespace swarmloc::hal::sys
