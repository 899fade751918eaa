#include <catch2/catch.hpp>
#include <cerrno>
#include <memory>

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

namespace {
// Counts copies and moves so a test can tell "moved" from "copied".
struct Counted {
  int copies = 0;
  int moves = 0;
  Counted() = default;
  Counted(const Counted& o) : copies(o.copies + 1), moves(o.moves) {}
  Counted(Counted&& o) noexcept : copies(o.copies), moves(o.moves + 1) {}
  Counted& operator=(const Counted&) = delete;
  Counted& operator=(Counted&&) = delete;
};

Result<Counted> counted(bool ok) {
  if (!ok) return errno_error("read /dev/ttyUSB0", EIO);
  return Counted{};
}

Result<int> through_assign(bool ok, int* copies) {
  SWARMLOC_TRY_ASSIGN(auto c, counted(ok));
  *copies = c.copies;
  return c.moves;
}

Result<std::unique_ptr<int>> boxed(int v) {
  if (v < 0) return make_error(ErrorKind::invalid_argument, "negative");
  return std::make_unique<int>(v);
}

Result<int> unbox_twice(int a, int b) {
  SWARMLOC_TRY_ASSIGN(auto first, boxed(a));
  int second = 0;
  SWARMLOC_TRY_ASSIGN(std::unique_ptr<int> p, boxed(b));  // two on consecutive lines
  SWARMLOC_TRY_ASSIGN(second, Result<int>(*p));           // into an existing lvalue
  return *first + second;
}

Status opened(int err) {
  if (err != 0) return errno_error("open /dev/i2c-1", err);
  return {};
}

Status bus_up(int err) {
  SWARMLOC_TRY(opened(err).with_context("LIDAR-Lite at 0x62"));
  return {};
}
}  // namespace

TEST_CASE("with_context prefixes the message and keeps kind and errno") {
  Error e = errno_error("open /dev/i2c-1", ENODEV);
  Error& same = e.with_context("bus 1");
  CHECK(&same == &e);  // an lvalue is edited in place
  CHECK(e.kind == ErrorKind::disconnected);
  CHECK(e.sys_errno == ENODEV);
  CHECK(e.message == "bus 1: open /dev/i2c-1");
  CHECK(e.describe() == "disconnected: bus 1: open /dev/i2c-1: No such device");

  const Error original = make_error(ErrorKind::crc, "status packet");
  const Error copy = original.with_context("ID 3");  // a const error is copied, not edited
  CHECK(original.message == "status packet");
  CHECK(copy.message == "ID 3: status packet");
  CHECK(copy.kind == ErrorKind::crc);

  CHECK(make_error(ErrorKind::timeout, "").with_context("camera").message == "camera");
  Error moved = make_error(ErrorKind::busy, "port").with_context("dxl");
  CHECK(moved.message == "dxl: port");
}

TEST_CASE("Result::with_context edits only errors and passes values through") {
  auto bad = counted(false).with_context("servo");
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().kind == ErrorKind::io);
  CHECK(bad.error().sys_errno == EIO);
  CHECK(bad.error().message == "servo: read /dev/ttyUSB0");
  auto good = counted(true).with_context("servo");
  REQUIRE(good.ok());
  CHECK(good->copies == 0);

  auto st = bus_up(EREMOTEIO);
  REQUIRE_FALSE(st.ok());
  CHECK(st.error().kind == ErrorKind::nack);
  CHECK(st.error().sys_errno == EREMOTEIO);
  CHECK(st.error().message == "LIDAR-Lite at 0x62: open /dev/i2c-1");
  CHECK(bus_up(0).ok());
  CHECK(Status{}.with_context("unused").ok());
}

TEST_CASE("SWARMLOC_TRY_ASSIGN moves the value and propagates the error unchanged") {
  int copies = -1;
  auto moves = through_assign(true, &copies);
  REQUIRE(moves.ok());
  CHECK(copies == 0);
  CHECK(*moves >= 1);
  auto bad = through_assign(false, &copies);
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().kind == ErrorKind::io);
  CHECK(bad.error().sys_errno == EIO);
  CHECK(bad.error().message == "read /dev/ttyUSB0");

  CHECK(*unbox_twice(2, 3) == 5);  // move-only values compile and arrive
  auto neg = unbox_twice(2, -1);
  REQUIRE_FALSE(neg.ok());
  CHECK(neg.error().kind == ErrorKind::invalid_argument);
  CHECK(neg.error().message == "negative");
}
