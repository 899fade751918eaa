// libgpiod v1.6 GPIO output line (the LIDAR-Lite POWER_EN line).
#include "swarmloc/hal/linux/gpio_line.hpp"

#include <gpiod.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <utility>

namespace swarmloc::hal::sys {

namespace {

class GpiodKernelLine final : public GpiodLineKernel {
 public:
  GpiodKernelLine(gpiod_chip* chip, gpiod_line* line, std::string consumer, bool active_low,
                  std::string name)
      : chip_(chip),
        line_(line),
        consumer_(std::move(consumer)),
        active_low_(active_low),
        name_(std::move(name)) {}
  GpiodKernelLine(const GpiodKernelLine&) = delete;
  GpiodKernelLine& operator=(const GpiodKernelLine&) = delete;
  ~GpiodKernelLine() override {
    // Closing the chip ends the request; the kernel leaves the pin's direction and level.
    gpiod_chip_close(chip_);
  }

  Status request_as_is() override {
    const gpiod_line_request_config config{consumer_.c_str(), GPIOD_LINE_REQUEST_DIRECTION_AS_IS,
                                           flags()};
    if (gpiod_line_request(line_, &config, 0) != 0) return request_error("as it is", errno);
    return {};
  }
  Status request_output(bool active) override {
    if (gpiod_line_request_output_flags(line_, consumer_.c_str(), flags(), active ? 1 : 0) != 0)
      return request_error("an output", errno);
    return {};
  }
  Status set_value(bool active) override {
    if (gpiod_line_set_value(line_, active ? 1 : 0) != 0)
      return errno_error("cannot set " + name_, errno);
    return {};
  }
  Status set_input() override {
    return set_config(GPIOD_LINE_REQUEST_DIRECTION_INPUT, 0, "an input");
  }
  Status set_output(bool active) override {
    return set_config(GPIOD_LINE_REQUEST_DIRECTION_OUTPUT, active ? 1 : 0, "an output");
  }
  [[nodiscard]] bool is_output() const override {
    // The cached line info may predate the request; refresh it (GPIO_GET_LINEINFO_IOCTL).
    (void)gpiod_line_update(line_);
    return gpiod_line_direction(line_) == GPIOD_LINE_DIRECTION_OUTPUT;
  }
  [[nodiscard]] std::string name() const override { return name_; }

 private:
  [[nodiscard]] int flags() const { return active_low_ ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0; }

  Status set_config(int direction, int value, const char* what) {
    if (gpiod_line_set_config(line_, direction, flags(), value) == 0) return {};
    const int err = errno;
    // GPIOHANDLE_SET_CONFIG_IOCTL arrived in Linux 5.5; older kernels answer EINVAL/ENOTTY.
    if (err == EINVAL || err == ENOTTY)
      return Error{ErrorKind::unsupported, err,
                   "cannot turn " + name_ + " into " + what +
                       " while holding it (needs Linux >= 5.5: GPIOHANDLE_SET_CONFIG_IOCTL)"};
    return errno_error("cannot turn " + name_ + " into " + std::string(what), err);
  }

  Error request_error(const char* how, int err) const {
    if (err == EBUSY) {
      const char* holder = gpiod_line_consumer(line_);
      return Error{ErrorKind::busy, err,
                   name_ + " is in use by '" + (holder ? holder : "another process") + "'"};
    }
    return errno_error(std::string("cannot request ") + name_ + " as " + how, err);
  }

  gpiod_chip* chip_;
  gpiod_line* line_;
  std::string consumer_;
  bool active_low_;
  std::string name_;
};

// The line stays requested for the object's lifetime; every change of direction or level is
// made on the held request, and destruction leaves the level as it is (no release to input).
class GpiodOutputLine final : public GpioLine {
 public:
  explicit GpiodOutputLine(std::unique_ptr<GpiodLineKernel> kernel) : kernel_(std::move(kernel)) {}

  Status init(GpioStart start) {
    if (start == GpioStart::as_is) {
      SWARMLOC_TRY(kernel_->request_as_is());
      driving_ = kernel_->is_output();
      return {};
    }
    SWARMLOC_TRY(kernel_->request_output(start == GpioStart::active));
    driving_ = true;
    return {};
  }

  Status set_active(bool active) override {
    if (driving_) return kernel_->set_value(active);
    SWARMLOC_TRY(kernel_->set_output(active));
    driving_ = true;
    return {};
  }

  Status release() override {
    if (!driving_) return {};
    SWARMLOC_TRY(kernel_->set_input());
    driving_ = false;
    return {};
  }

  [[nodiscard]] std::string describe() const override {
    return "gpiod " + kernel_->name() + (driving_ ? " (output)" : " (input, not driven)");
  }

 private:
  std::unique_ptr<GpiodLineKernel> kernel_;
  bool driving_ = false;
};

}  // namespace

Result<std::unique_ptr<GpioLine>> make_gpiod_line(std::unique_ptr<GpiodLineKernel> kernel,
                                                  GpioStart start) {
  if (!kernel) return make_error(ErrorKind::invalid_argument, "no gpiod line");
  auto line = std::make_unique<GpiodOutputLine>(std::move(kernel));
  SWARMLOC_TRY(line->init(start));
  return std::unique_ptr<GpioLine>(std::move(line));
}

namespace {

bool all_digits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

class KernelGpioChips final : public GpioChipDirectory {
 public:
  [[nodiscard]] std::vector<std::string> chip_paths() const override {
    std::vector<std::pair<unsigned long, std::string>> found;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator("/dev", ec)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("gpiochip", 0) == 0 && all_digits(name.substr(8)))
        found.emplace_back(std::stoul(name.substr(8)), e.path().string());
    }
    std::sort(found.begin(), found.end());
    std::vector<std::string> out;
    for (auto& f : found) out.push_back(std::move(f.second));
    return out;
  }
  [[nodiscard]] Result<std::string> label(const std::string& path) const override {
    // Opening a chip only reads its info (GPIO_GET_CHIPINFO_IOCTL); no line is requested.
    gpiod_chip* c = gpiod_chip_open(path.c_str());
    if (c == nullptr) return errno_error(path, errno);
    std::string l = gpiod_chip_label(c);
    gpiod_chip_close(c);
    return l;
  }
};

}  // namespace

const GpioChipDirectory& kernel_gpio_chips() {
  static const KernelGpioChips k;
  return k;
}

Result<std::string> find_gpio_chip(const std::string& chip, const GpioChipDirectory& chips) {
  if (chip.empty()) return make_error(ErrorKind::invalid_argument, "GPIO chip name is empty");
  if (all_digits(chip)) return "/dev/gpiochip" + chip;
  if (chip.rfind("/dev/", 0) == 0) return chip;
  const std::vector<std::string> paths = chips.chip_paths();
  if (std::find(paths.begin(), paths.end(), "/dev/" + chip) != paths.end()) return "/dev/" + chip;
  std::string seen, unreadable;
  int first_errno = 0;
  for (const auto& p : paths) {
    auto l = chips.label(p);
    if (l && *l == chip) return p;
    if (l) {
      seen += (seen.empty() ? "" : ", ") + p + " '" + *l + "'";
    } else {
      if (first_errno == 0) first_errno = l.error().sys_errno;
      const int err = l.error().sys_errno;
      unreadable += (unreadable.empty() ? "" : "; ") + p + ": " +
                    (err != 0 ? std::strerror(err) : l.error().message);
    }
  }
  std::string msg = "no GPIO chip '" + chip + "'";
  msg += seen.empty() ? " (no chip could be read" : " (chips: " + seen;
  if (!unreadable.empty()) {
    msg += "; not readable, so the label may be on one of them: " + unreadable;
    if (first_errno == EACCES) msg += " (is the user in group gpio? see docs/udev.md)";
  }
  msg += ")";
  return make_error(ErrorKind::not_found, std::move(msg));
}

Result<std::unique_ptr<GpioLine>> open_gpio_line(const std::string& chip, unsigned offset,
                                                 const std::string& consumer, bool active_low,
                                                 GpioStart start) {
  if (chip.empty()) return make_error(ErrorKind::invalid_argument, "GPIO chip name is empty");
  if (consumer.empty())
    return make_error(ErrorKind::invalid_argument, "GPIO consumer label is empty");
  SWARMLOC_TRY_ASSIGN(auto path, find_gpio_chip(chip));
  errno = 0;
  gpiod_chip* c = gpiod_chip_open(path.c_str());
  if (c == nullptr) {
    const int err = errno != 0 ? errno : ENOENT;
    if (err == ENOENT || err == ENODEV || err == ENOTTY)
      return Error{ErrorKind::not_found, err, "no GPIO chip '" + chip + "'"};
    if (err == EACCES)
      return Error{
          ErrorKind::io, err,
          "cannot open GPIO chip '" + chip + "' (is the user in group gpio? see docs/udev.md)"};
    return errno_error("cannot open GPIO chip '" + chip + "'", err);
  }
  const unsigned lines = gpiod_chip_num_lines(c);
  const std::string chip_name = gpiod_chip_name(c);
  if (offset >= lines) {
    gpiod_chip_close(c);
    return make_error(ErrorKind::invalid_argument, "GPIO line " + std::to_string(offset) +
                                                       " is beyond " + chip_name + "'s " +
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
      std::make_unique<GpiodKernelLine>(c, l, consumer, active_low, std::move(name)), start);
}

}  // namespace swarmloc::hal::sys
