#include <catch2/catch.hpp>
#include <cerrno>

#include "swarmloc/hal/result.hpp"

using namespace swarmloc::hal;

namespace {
Result<int> half(int v) {
  if (v % 2) return make_error(ErrorKind::invalid_argument, "odd value " + std::to_string(v));
  return v / 2;
}
Status chained(int v) {
  SWARMLOC_TRY(half(v));
  return {};
}
}  // namespace

TEST_CASE("a Result holds either a value or an error") {
  auto ok = half(4);
  REQUIRE(ok.ok());
  CHECK(*ok == 2);
  auto bad = half(3);
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().kind == ErrorKind::invalid_argument);
  CHECK(bad.error().describe() == "invalid_argument: odd value 3");
  CHECK(bad.value_or(-1) == -1);
}

TEST_CASE("SWARMLOC_TRY propagates the first error") {
  CHECK(chained(2).ok());
  auto r = chained(5);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().message == "odd value 5");
}

TEST_CASE("errno errors are classified and keep the system message") {
  CHECK(errno_error("open /dev/ttyUSB0", ENODEV).kind == ErrorKind::disconnected);
  CHECK(errno_error("addr 0x62", EREMOTEIO).kind == ErrorKind::nack);
  CHECK(errno_error("addr 0x62", ENXIO).kind == ErrorKind::nack);
  CHECK(errno_error("lock", EBUSY).kind == ErrorKind::busy);
  CHECK(errno_error("open", ENOENT).kind == ErrorKind::not_found);
  auto e = errno_error("read /dev/i2c-1", EIO);
  CHECK(e.kind == ErrorKind::io);
  CHECK(e.describe().find("Input/output error") != std::string::npos);
}
