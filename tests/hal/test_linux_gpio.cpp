// The libgpiod backend's direction state machine through its seam, and its open errors.
#include <cerrno>
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "swarmloc/hal/linux/gpio_line.hpp"

using namespace swarmloc::hal;
using namespace swarmloc::hal::sys;

namespace {

struct LineLog {
  std::vector<std::string> calls;
  bool requested = false;
  int fail_output_errno = 0;
};

class FakeLine final : public GpiodLineKernel {
 public:
  explicit FakeLine(LineLog& log) : log_(log) {}
  Status request_input() override {
    REQUIRE_FALSE(log_.requested);  // libgpiod v1 refuses a second request of a held line
    log_.calls.push_back("input");
    log_.requested = true;
    return {};
  }
  Status request_output(bool active) override {
    REQUIRE_FALSE(log_.requested);
    if (log_.fail_output_errno != 0) {
      log_.calls.push_back("output failed");
      return errno_error("request", log_.fail_output_errno);
    }
    log_.calls.push_back(active ? "output 1" : "output 0");
    log_.requested = true;
    return {};
  }
  Status set_value(bool active) override {
    REQUIRE(log_.requested);
    log_.calls.push_back(active ? "set 1" : "set 0");
    return {};
  }
  void release() override {
    REQUIRE(log_.requested);
    log_.calls.push_back("release");
    log_.requested = false;
  }
  [[nodiscard]] std::string name() const override { return "gpiochip9 line 4"; }

 private:
  LineLog& log_;
};

using Calls = std::vector<std::string>;

}  // namespace

TEST_CASE("opening a gpiod line holds it as an input without driving it") {
  LineLog log;
  {
    auto line = make_gpiod_line(std::make_unique<FakeLine>(log));
    REQUIRE(line.ok());
    CHECK(log.calls == Calls{"input"});
    CHECK_THAT((*line)->describe(), Catch::Contains("gpiochip9 line 4") && Catch::Contains("released"));
  }
  CHECK(log.calls == Calls{"input", "release"});  // destroyed: the line goes back
}

TEST_CASE("the first set_active re-requests the line as an output at the wanted level") {
  LineLog log;
  auto line = std::move(make_gpiod_line(std::make_unique<FakeLine>(log))).value();
  REQUIRE(line->set_active(false).ok());
  REQUIRE(line->set_active(true).ok());
  REQUIRE(line->set_active(false).ok());
  CHECK(log.calls == Calls{"input", "release", "output 0", "set 1", "set 0"});
  CHECK_THAT(line->describe(), Catch::Contains("output"));
}

TEST_CASE("release hands the line back to its pull as an input, and is idempotent") {
  LineLog log;
  auto line = std::move(make_gpiod_line(std::make_unique<FakeLine>(log))).value();
  REQUIRE(line->set_active(true).ok());
  REQUIRE(line->release().ok());
  REQUIRE(line->release().ok());
  CHECK(log.calls == Calls{"input", "release", "output 1", "release", "input"});
  REQUIRE(line->set_active(true).ok());  // and can drive again
  CHECK(log.calls.back() == "output 1");
}

TEST_CASE("a refused output request reports the error and keeps the line as input") {
  LineLog log;
  auto line = std::move(make_gpiod_line(std::make_unique<FakeLine>(log))).value();
  log.fail_output_errno = EBUSY;
  auto r = line->set_active(true);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == ErrorKind::busy);
  CHECK(log.calls == Calls{"input", "release", "output failed", "input"});
  CHECK(log.requested);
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
