// libgpiod v1.6 GPIO output line (the LIDAR-Lite POWER_EN line).
#include "swarmloc/hal/linux/gpio_line.hpp"

#include <gpiod.h>

#include <cerrno>
#include <utility>

namespace swarmloc::hal::sys {

namespace {

class GpiodKernelLine final : public GpiodLineKernel {
 public:
  GpiodKernelLine(gpiod_chip* chip, gpiod_line* line, std::string consumer, bool active_low,
                  std::string name)
      : chip_(chip), line_(line), consumer_(std::move(consumer)), active_low_(active_low),
        name_(std::move(name)) {}
  GpiodKernelLine(const GpiodKernelLine&) = delete;
  GpiodKernelLine& operator=(const GpiodKernelLine&) = delete;
  ~GpiodKernelLine() override {
    // Closing the chip releases every line requested through it.
    gpiod_chip_close(chip_);
  }

  Status request_input() override {
    if (gpiod_line_request_input_flags(line_, consumer_.c_str(), flags()) != 0)
      return request_error("input", errno);
    return {};
  }
  Status request_output(bool active) override {
    if (gpiod_line_request_output_flags(line_, consumer_.c_str(), flags(), active ? 1 : 0) != 0)
      return request_error("output", errno);
    return {};
  }
  Status set_value(bool active) override {
    if (gpiod_line_set_value(line_, active ? 1 : 0) != 0)
      return errno_error("cannot set " + name_, errno);
    return {};
  }
  void release() override { gpiod_line_release(line_); }
  [[nodiscard]] std::string name() const override { return name_; }

 private:
  [[nodiscard]] int flags() const { return active_low_ ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0; }

  Error request_error(const char* direction, int err) const {
    if (err == EBUSY) {
      const char* holder = gpiod_line_consumer(line_);
      return Error{ErrorKind::busy, err,
                   name_ + " is in use by '" + (holder ? holder : "another process") + "'"};
    }
    return errno_error(std::string("cannot request ") + name_ + " as " + direction, err);
  }

  gpiod_chip* chip_;
  gpiod_line* line_;
  std::string consumer_;
  bool active_low_;
  std::string name_;
};

class GpiodOutputLine final : public GpioLine {
 public:
  explicit GpiodOutputLine(std::unique_ptr<GpiodLineKernel> kernel) : kernel_(std::move(kernel)) {}
  ~GpiodOutputLine() override {
    if (requested_) kernel_->release();
  }

  Status init() {
    SWARMLOC_TRY(kernel_->request_input());
    requested_ = true;
    return {};
  }

  Status set_active(bool active) override {
    if (driving_) return kernel_->set_value(active);
    // A v1 line request fixes the direction: switching means releasing and requesting
    // again, with the wanted level as the initial value so the line never glitches.
    if (requested_) kernel_->release();
    requested_ = false;
    if (auto r = kernel_->request_output(active); !r) {
      (void)reacquire_input();  // try not to lose the line; the first error is the one reported
      return r;
    }
    requested_ = true;
    driving_ = true;
    return {};
  }

  Status release() override {
    if (!driving_ && requested_) return {};  // already an input
    if (requested_) kernel_->release();
    requested_ = false;
    driving_ = false;
    return reacquire_input();
  }

  [[nodiscard]] std::string describe() const override {
    return "gpiod " + kernel_->name() + (driving_ ? " (output)" : " (released)");
  }

 private:
  Status reacquire_input() {
    SWARMLOC_TRY(kernel_->request_input());
    requested_ = true;
    return {};
  }

  std::unique_ptr<GpiodLineKernel> kernel_;
  bool requested_ = false;
  bool driving_ = false;
};

}  // namespace

Result<std::unique_ptr<GpioLine>> make_gpiod_line(std::unique_ptr<GpiodLineKernel> kernel) {
  if (!kernel) return make_error(ErrorKind::invalid_argument, "no gpiod line");
  auto line = std::make_unique<GpiodOutputLine>(std::move(kernel));
  SWARMLOC_TRY(line->init());
  return std::unique_ptr<GpioLine>(std::move(line));
}

Result<std::unique_ptr<GpioLine>> open_gpio_line(const std::string& chip, unsigned offset,
                                                 const std::string& consumer, bool active_low) {
  if (chip.empty()) return make_error(ErrorKind::invalid_argument, "GPIO chip name is empty");
  if (consumer.empty())
    return make_error(ErrorKind::invalid_argument, "GPIO consumer label is empty");
  errno = 0;
  gpiod_chip* c = gpiod_chip_open_lookup(chip.c_str());
  if (c == nullptr) {
    const int err = errno != 0 ? errno : ENOENT;
    if (err == ENOENT || err == ENODEV || err == ENOTTY)
      return Error{ErrorKind::not_found, err, "no GPIO chip '" + chip + "'"};
    if (err == EACCES)
      return Error{ErrorKind::io, err,
                   "cannot open GPIO chip '" + chip + "' (is the user in group gpio? see docs/udev.md)"};
    return errno_error("cannot open GPIO chip '" + chip + "'", err);
  }
  const unsigned lines = gpiod_chip_num_lines(c);
  const std::string chip_name = gpiod_chip_name(c);
  if (offset >= lines) {
    gpiod_chip_close(c);
    return make_error(ErrorKind::invalid_argument,
                      "GPIO line " + std::to_string(offset) + " is beyond " + chip_name + "'s " +
                          std::to_string(lines) + " lines");
  }
  gpiod_line* l = gpiod_chip_get_line(c, offset);
  if (l == nullptr) {
    const int err = errno;
    gpiod_chip_close(c);
    return errno_error("cannot get line " + std::to_string(offset) + " of " + chip_name, err);
  }
  std::string name = chip_name + " line " + std::to_string(offset);
  if (active_low) name += " (active-low)";
  return make_gpiod_line(
      std::make_unique<GpiodKernelLine>(c, l, consumer, active_low, std::move(name)));
}

}  // namespace swarmloc::hal::sys
