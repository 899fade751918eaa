// The libgpiod backend's direction state machine through its seam, and its open errors.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

#include "swarmloc/hal/linux/gpio_line.hpp"

using namespace swarmloc::hal;
using namespace swarmloc::hal::sys;

namespace {

// The pin as the kernel keeps it: a request does not change it unless it says so, and the
// end of a request (the fake's destruction) leaves it exactly as it is.
struct Pin {
  Pin() = default;
  Pin(bool driven_, bool level_) : driven(driven_), level(level_) {}
  bool driven = false;  // output
  bool level = false;   // logical level while driven
  bool requested = false;
  std::vector<std::string> calls;
  int fail_config_errno = 0;
};

class FakeLine final : public GpiodLineKernel {
 public:
  explicit FakeLine(Pin& pin) : pin_(pin) {}
  ~FakeLine() override {
    pin_.calls.push_back("close");
    pin_.requested = false;
  }
  Status request_as_is() override {
    REQUIRE_FALSE(pin_.requested);  // libgpiod v1 refuses a second request of a held line
    pin_.calls.push_back("request as-is");
    pin_.requested = true;
    return {};
  }
  Status request_output(bool active) override {
    REQUIRE_FALSE(pin_.requested);
    pin_.calls.push_back(active ? "request output 1" : "request output 0");
    pin_.requested = pin_.driven = true;
    pin_.level = active;
    return {};
  }
  Status set_value(bool active) override {
    REQUIRE(pin_.requested);
    REQUIRE(pin_.driven);  // gpiod_line_set_value on an input fails in the kernel
    pin_.calls.push_back(active ? "set 1" : "set 0");
    pin_.level = active;
    return {};
  }
  Status set_input() override {
    REQUIRE(pin_.requested);
    if (pin_.fail_config_errno != 0) return errno_error("set_config", pin_.fail_config_errno);
    pin_.calls.push_back("config input");
    pin_.driven = false;
    return {};
  }
  Status set_output(bool active) override {
    REQUIRE(pin_.requested);
    if (pin_.fail_config_errno != 0) return errno_error("set_config", pin_.fail_config_errno);
    pin_.calls.push_back(active ? "config output 1" : "config output 0");
    pin_.driven = true;
    pin_.level = active;
    return {};
  }
  [[nodiscard]] bool is_output() const override { return pin_.driven; }
  [[nodiscard]] std::string name() const override { return "gpiochip9 line 4"; }

 private:
  Pin& pin_;
};

using Calls = std::vector<std::string>;

std::unique_ptr<GpioLine> open_fake(Pin& pin, GpioStart start) {
  auto line = make_gpiod_line(std::make_unique<FakeLine>(pin), start);
  REQUIRE(line.ok());
  return std::move(line).value();
}

}  // namespace

TEST_CASE("opening a line 'as is' keeps the level a previous run left it driving") {
  Pin pin{true, true};  // the last process powered the LiDAR and exited
  auto line = open_fake(pin, GpioStart::as_is);
  CHECK(pin.calls == Calls{"request as-is"});
  CHECK(pin.driven);
  CHECK(pin.level);
  CHECK_THAT(line->describe(), Catch::Contains("gpiochip9 line 4") && Catch::Contains("output"));
  REQUIRE(line->set_active(false).ok());  // already an output: only the value changes
  CHECK(pin.calls == Calls{"request as-is", "set 0"});
}

TEST_CASE("opening at a configured level drives it from the request on") {
  Pin pin;  // undriven: the pull decides until the request
  auto line = open_fake(pin, GpioStart::active);
  CHECK(pin.calls == Calls{"request output 1"});
  CHECK(pin.driven);
  CHECK(pin.level);
  Pin other{true, true};
  auto off = open_fake(other, GpioStart::inactive);
  CHECK(other.calls == Calls{"request output 0"});
  CHECK_FALSE(other.level);
}

TEST_CASE("closing a driven line leaves it driven at its level: a restart does not cut the power") {
  Pin pin;
  {
    auto line = open_fake(pin, GpioStart::active);
    REQUIRE(line->set_active(false).ok());
    REQUIRE(line->set_active(true).ok());
  }
  CHECK(pin.calls == Calls{"request output 1", "set 0", "set 1", "close"});
  CHECK(pin.driven);
  CHECK(pin.level);
  // The next run opens it as it is and never drops it.
  auto again = open_fake(pin, GpioStart::as_is);
  CHECK(pin.driven);
  CHECK(pin.level);
}

TEST_CASE("release and re-drive change the held line's direction in place, never releasing it") {
  Pin pin;
  auto line = open_fake(pin, GpioStart::active);
  REQUIRE(line->release().ok());
  CHECK_FALSE(pin.driven);
  CHECK(pin.requested);  // still ours: no window for another consumer
  CHECK_THAT(line->describe(), Catch::Contains("not driven"));
  REQUIRE(line->release().ok());  // idempotent
  REQUIRE(line->set_active(true).ok());
  REQUIRE(line->set_active(false).ok());
  CHECK(pin.calls == Calls{"request output 1", "config input", "config output 1", "set 0"});
}

TEST_CASE("an input left by a previous run is turned into an output in place at the wanted level") {
  Pin pin;
  auto line = open_fake(pin, GpioStart::as_is);
  CHECK_THAT(line->describe(), Catch::Contains("not driven"));
  REQUIRE(line->set_active(true).ok());
  CHECK(pin.calls == Calls{"request as-is", "config output 1"});
  CHECK(pin.level);
}

TEST_CASE("a refused direction change is reported and the line stays held as it was") {
  Pin pin;
  auto line = open_fake(pin, GpioStart::as_is);
  pin.fail_config_errno = EINVAL;
  auto r = line->set_active(true);
  REQUIRE_FALSE(r.ok());
  CHECK(pin.requested);
  CHECK_FALSE(pin.driven);
  CHECK(pin.calls == Calls{"request as-is"});
  pin.fail_config_errno = 0;
  REQUIRE(line->set_active(true).ok());  // a later attempt still works on the same request
  CHECK(pin.driven);
}

TEST_CASE("opening a GPIO chip that does not exist names it") {
  auto r = open_gpio_line("gpiochip-swarmloc-none", 0);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == ErrorKind::not_found);
  CHECK_THAT(r.error().message, Catch::Contains("gpiochip-swarmloc-none"));
  CHECK(open_gpio_line("/dev/swarmloc-no-gpiochip", 3).error().kind == ErrorKind::not_found);
  CHECK(open_gpio_line("", 0).error().kind == ErrorKind::invalid_argument);
  CHECK(open_gpio_line("gpiochip0", 0, "").error().kind == ErrorKind::invalid_argument);
}

namespace {
// /dev/gpiochip* as find_gpio_chip sees it: a label per readable chip, an errno per unreadable one.
struct FakeChips final : GpioChipDirectory {
  std::vector<std::pair<std::string, std::string>> labels;  // path -> label
  std::vector<std::pair<std::string, int>> unreadable;      // path -> errno of the open
  mutable int opened = 0;
  [[nodiscard]] std::vector<std::string> chip_paths() const override {
    std::vector<std::string> out;
    for (const auto& l : labels) out.push_back(l.first);
    for (const auto& u : unreadable) out.push_back(u.first);
    std::sort(out.begin(), out.end());
    return out;
  }
  [[nodiscard]] Result<std::string> label(const std::string& path) const override {
    ++opened;
    for (const auto& u : unreadable)
      if (u.first == path) return errno_error(path, u.second);
    for (const auto& l : labels)
      if (l.first == path) return l.second;
    return errno_error(path, ENOENT);
  }
};
}  // namespace

TEST_CASE("gpio chip by label: an unreadable chip before it does not hide the label") {
  FakeChips chips;
  chips.unreadable = {{"/dev/gpiochip0", EACCES}};
  chips.labels = {{"/dev/gpiochip1", "tegra-gpio-aon"}, {"/dev/gpiochip2", "tegra-gpio"}};
  auto p = find_gpio_chip("tegra-gpio", chips);
  REQUIRE(p.ok());
  CHECK(*p == "/dev/gpiochip2");
}

TEST_CASE(
    "gpio chip by label: not found names the chips read and the ones that could not be, and why") {
  FakeChips chips;
  chips.labels = {{"/dev/gpiochip0", "max77620-gpio"}};
  chips.unreadable = {{"/dev/gpiochip1", EACCES}, {"/dev/gpiochip2", EBUSY}};
  auto p = find_gpio_chip("tegra-gpio", chips);
  REQUIRE_FALSE(p.ok());
  CHECK(p.error().kind == ErrorKind::not_found);
  const std::string& m = p.error().message;
  CHECK_THAT(m, Catch::Contains("no GPIO chip 'tegra-gpio'"));
  CHECK_THAT(m, Catch::Contains("/dev/gpiochip0 'max77620-gpio'"));
  CHECK_THAT(m, Catch::Contains(std::string("/dev/gpiochip1: ") + std::strerror(EACCES)));
  CHECK_THAT(m, Catch::Contains(std::string("/dev/gpiochip2: ") + std::strerror(EBUSY)));
  CHECK_THAT(m, Catch::Contains("group gpio"));
}

TEST_CASE("gpio chip by number, path or node name needs no label scan") {
  FakeChips chips;
  chips.labels = {{"/dev/gpiochip0", "a"}, {"/dev/gpiochip1", "b"}};
  CHECK(find_gpio_chip("1", chips).value() == "/dev/gpiochip1");
  CHECK(find_gpio_chip("/dev/gpiochip0", chips).value() == "/dev/gpiochip0");
  CHECK(find_gpio_chip("gpiochip1", chips).value() == "/dev/gpiochip1");
  CHECK(chips.opened == 0);
  CHECK(find_gpio_chip("b", chips).value() == "/dev/gpiochip1");
  CHECK(find_gpio_chip("", chips).error().kind == ErrorKind::invalid_argument);
  auto none = find_gpio_chip("c", chips);
  REQUIRE_FALSE(none.ok());
  CHECK_THAT(none.error().message, !Catch::Contains("not readable"));
}
