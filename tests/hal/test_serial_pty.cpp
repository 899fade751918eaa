// The real termios backend against a pseudo-terminal: what the XL430 simulator will sit on.
#include <pthread.h>
#include <signal.h>

#include <array>
#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <functional>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include "swarmloc/hal/linux/serial_port.hpp"

using namespace swarmloc::hal;
using namespace swarmloc::hal::sys;
using namespace std::chrono_literals;

namespace {

TimePoint now() {
  return SystemClock::instance().now();
}

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// Reads exactly n bytes or fails the test when `deadline` passes first.
std::vector<std::uint8_t> read_exactly(ByteStream& s, std::size_t n, TimePoint deadline) {
  std::vector<std::uint8_t> out(n);
  std::size_t got = 0;
  while (got < n) {
    auto r = s.read_some(std::span<std::uint8_t>(out).subspan(got), deadline);
    if (!r) FAIL("read_some: " << r.error().describe() << " after " << got << " of " << n);
    got += *r;
  }
  return out;
}

std::string as_string(const std::vector<std::uint8_t>& v) {
  return {v.begin(), v.end()};
}

struct PtyFixture {
  PtyFixture() {
    auto p = open_pty_master();
    REQUIRE(p.ok());
    pty = std::move(p).value();
  }
  std::unique_ptr<ByteStream> open_client(SerialOptions options = {}) {
    auto port = open_serial_port(pty.slave_path, options);
    if (!port) FAIL("open_serial_port: " << port.error().describe());
    return std::move(port).value();
  }
  PtyPair pty;
};

}  // namespace

TEST_CASE_METHOD(PtyFixture, "all 256 byte values pass both ways through a pty untouched") {
  auto client = open_client();
  std::vector<std::uint8_t> all(256);
  std::iota(all.begin(), all.end(), std::uint8_t{0});  // incl. CR, LF, ^C, XON/XOFF, DEL

  REQUIRE(pty.master->write(all).ok());
  CHECK(read_exactly(*client, 256, now() + 1s) == all);

  std::vector<std::uint8_t> reversed(all.rbegin(), all.rend());
  REQUIRE(client->write(reversed).ok());
  CHECK(read_exactly(*pty.master, 256, now() + 1s) == reversed);

  CHECK(client->stats().bytes_written == 256);
  CHECK(client->stats().bytes_read == 256);
  CHECK(pty.master->stats().bytes_read == 256);
}

TEST_CASE_METHOD(PtyFixture, "a read with nothing to read times out at its deadline, not before") {
  auto client = open_client();
  std::array<std::uint8_t, 8> buf{};
  for (const auto wait : {5ms, 30ms}) {
    const auto t0 = now();
    auto r = client->read_some(buf, t0 + wait);
    const auto elapsed = now() - t0;
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().kind == ErrorKind::timeout);
    CHECK(elapsed >= wait);
    CHECK(elapsed < wait + 15ms);  // ppoll sleeps to the deadline; the slack is scheduling
  }
  CHECK(client->stats().read_timeouts == 2);
}

TEST_CASE_METHOD(PtyFixture, "a deadline already past still returns bytes that are waiting") {
  auto client = open_client();
  REQUIRE(pty.master->write(bytes("x")).ok());
  std::this_thread::sleep_for(20ms);  // let the pty push the byte to the slave
  std::array<std::uint8_t, 4> buf{};
  auto r = client->read_some(buf, now() - 1s);
  REQUIRE(r.ok());
  CHECK(*r == 1);
  CHECK(buf[0] == 'x');
  auto empty = client->read_some(buf, now() - 1s);
  REQUIRE_FALSE(empty.ok());
  CHECK(empty.error().kind == ErrorKind::timeout);
}

TEST_CASE_METHOD(PtyFixture, "a waiting read wakes as soon as a byte arrives") {
  auto client = open_client();
  std::thread writer([&] {
    std::this_thread::sleep_for(20ms);
    (void)pty.master->write(bytes("A"));
  });
  std::array<std::uint8_t, 4> buf{};
  const auto t0 = now();
  auto r = client->read_some(buf, t0 + 2s);
  const auto elapsed = now() - t0;
  writer.join();
  REQUIRE(r.ok());
  CHECK(buf[0] == 'A');
  CHECK(elapsed >= 15ms);
  CHECK(elapsed < 500ms);  // far from the 2 s deadline
}

namespace {
void ignore_signal(int) {}
}  // namespace

TEST_CASE_METHOD(PtyFixture,
                 "a signal during a read neither ends it early nor loses the deadline") {
  auto client = open_client();
  struct sigaction sa {};
  sa.sa_handler = ignore_signal;  // no SA_RESTART: ppoll returns EINTR
  struct sigaction old {};
  REQUIRE(::sigaction(SIGUSR1, &sa, &old) == 0);
  const pthread_t reader = ::pthread_self();
  std::thread interrupter([reader] {
    for (int i = 0; i < 3; ++i) {
      std::this_thread::sleep_for(8ms);
      ::pthread_kill(reader, SIGUSR1);
    }
  });
  std::array<std::uint8_t, 4> buf{};
  const auto t0 = now();
  auto r = client->read_some(buf, t0 + 50ms);
  const auto elapsed = now() - t0;
  interrupter.join();
  ::sigaction(SIGUSR1, &old, nullptr);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == ErrorKind::timeout);
  CHECK(elapsed >= 50ms);
  CHECK(elapsed < 65ms);
}

TEST_CASE("a hang-up of the far side is reported as disconnected") {
  auto p = open_pty_master();
  REQUIRE(p.ok());
  auto client = open_serial_port(p->slave_path);
  REQUIRE(client.ok());
  REQUIRE(p->master->write(bytes("last")).ok());
  std::this_thread::sleep_for(20ms);
  p->master.reset();  // the adapter is unplugged

  std::array<std::uint8_t, 16> buf{};
  const auto t0 = now();
  auto r = (*client)->read_some(buf, t0 + 1s);
  // Bytes that were already delivered may still be read; after them comes the hang-up.
  if (r.ok()) r = (*client)->read_some(buf, t0 + 1s);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == ErrorKind::disconnected);
  CHECK(now() - t0 < 500ms);  // reported at once, not at the deadline
  auto w = (*client)->write(bytes("ping"));
  REQUIRE_FALSE(w.ok());
  CHECK(w.error().kind == ErrorKind::disconnected);
}

TEST_CASE_METHOD(PtyFixture,
                 "a reader woken for a byte another reader took waits on, it is not a hang-up") {
  // Two descriptors on one tty share its input queue: both are woken for each byte, one
  // gets it and the other's read finds nothing, which with VMIN = VTIME = 0 returns 0.
  SerialOptions shared;
  shared.exclusive = false;
  auto a = open_client(shared);
  auto b = open_client(shared);
  constexpr int kBytes = 300;  // the race is lost by one reader in a share of the rounds
  std::atomic<int> received{0};
  std::atomic<bool> done{false};
  std::vector<std::string> errors[2];
  const auto reader = [&](ByteStream& s, std::vector<std::string>& errs) {
    std::array<std::uint8_t, 4> buf{};
    while (!done) {
      auto r = s.read_some(buf, now() + 20ms);
      if (r)
        received += static_cast<int>(*r);
      else if (r.error().kind != ErrorKind::timeout)
        errs.push_back(r.error().describe());
    }
  };
  std::thread ta(reader, std::ref(*a), std::ref(errors[0]));
  std::thread tb(reader, std::ref(*b), std::ref(errors[1]));
  for (int i = 0; i < kBytes; ++i) {
    REQUIRE(pty.master->write(bytes("x")).ok());
    std::this_thread::sleep_for(500us);
  }
  for (int i = 0; i < 200 && received < kBytes; ++i) std::this_thread::sleep_for(5ms);
  done = true;
  ta.join();
  tb.join();
  CHECK(errors[0].empty());
  CHECK(errors[1].empty());
  CHECK(received == kBytes);
}

TEST_CASE_METHOD(PtyFixture, "a second exclusive open of the same port is busy: port in use") {
  auto first = open_client();
  auto second = open_serial_port(pty.slave_path);
  REQUIRE_FALSE(second.ok());
  CHECK(second.error().kind == ErrorKind::busy);
  CHECK_THAT(second.error().message,
             Catch::Contains("port in use") && Catch::Contains(pty.slave_path));
  first.reset();
  CHECK(open_serial_port(pty.slave_path).ok());  // the lock goes with the descriptor
}

TEST_CASE_METHOD(PtyFixture, "a non-exclusive open shares the port") {
  SerialOptions shared;
  shared.exclusive = false;
  auto first = open_client(shared);
  auto second = open_serial_port(pty.slave_path, shared);
  CHECK(second.ok());
}

TEST_CASE_METHOD(PtyFixture, "any baud rate is accepted on a pty and read back from the kernel") {
  CHECK(is_standard_baud(57600));
  CHECK(is_standard_baud(1000000));
  CHECK(is_standard_baud(4000000));
  CHECK_FALSE(is_standard_baud(250000));
  CHECK_FALSE(is_standard_baud(4500000));  // XL430 rate without a glibc Bxxx constant
  for (const std::uint32_t baud : {57600U, 1000000U, 250000U, 4500000U, 3000000U, 12345U}) {
    SerialOptions o;
    o.baud = baud;
    auto port = open_client(o);
    // describe() reports the rate TCGETS2 returned after setting it.
    CHECK_THAT(port->describe(), Catch::Contains("at " + std::to_string(baud) + " baud"));
    CHECK((port->describe().find("BOTHER") != std::string::npos) == !is_standard_baud(baud));
    REQUIRE(pty.master->write(bytes("ok")).ok());
    CHECK(as_string(read_exactly(*port, 2, now() + 1s)) == "ok");
  }
}

TEST_CASE_METHOD(PtyFixture, "flush_input drops stale bytes and a later read sees only new ones") {
  auto client = open_client();
  REQUIRE(pty.master->write(bytes("stale reply")).ok());
  std::this_thread::sleep_for(20ms);
  REQUIRE(client->flush_input().ok());
  CHECK(client->stats().flushed_bytes == 11);
  REQUIRE(pty.master->write(bytes("fresh")).ok());
  CHECK(as_string(read_exactly(*client, 5, now() + 1s)) == "fresh");
  std::array<std::uint8_t, 4> buf{};
  CHECK(client->read_some(buf, now() + 5ms).error().kind == ErrorKind::timeout);
}

TEST_CASE_METHOD(PtyFixture, "bytes sent before the client opened are not delivered to it") {
  REQUIRE(pty.master->write(bytes("boot noise")).ok());
  std::this_thread::sleep_for(10ms);
  auto client = open_client();
  std::array<std::uint8_t, 16> buf{};
  CHECK(client->read_some(buf, now() + 10ms).error().kind == ErrorKind::timeout);
}

TEST_CASE_METHOD(PtyFixture,
                 "the simulator side waits without a hang-up before and between clients") {
  std::array<std::uint8_t, 4> buf{};
  CHECK(pty.master->read_some(buf, now() + 5ms).error().kind == ErrorKind::timeout);
  {
    auto client = open_client();
    REQUIRE(client->write(bytes("1")).ok());
    CHECK(as_string(read_exactly(*pty.master, 1, now() + 1s)) == "1");
  }
  CHECK(pty.master->read_some(buf, now() + 5ms).error().kind == ErrorKind::timeout);
  auto again = open_client();
  REQUIRE(again->write(bytes("2")).ok());
  CHECK(as_string(read_exactly(*pty.master, 1, now() + 1s)) == "2");
  CHECK_THAT(pty.master->describe(), Catch::Contains(pty.slave_path));
}

TEST_CASE("opening a serial port that cannot be one gives an error naming it") {
  auto missing = open_serial_port("/dev/swarmloc-no-such-tty");
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().kind == ErrorKind::not_found);
  CHECK_THAT(missing.error().message, Catch::Contains("/dev/swarmloc-no-such-tty"));

  auto not_tty = open_serial_port("/dev/null");
  REQUIRE_FALSE(not_tty.ok());
  CHECK(not_tty.error().kind == ErrorKind::unsupported);
  CHECK_THAT(not_tty.error().message,
             Catch::Contains("/dev/null") && Catch::Contains("not a terminal"));

  auto empty = open_serial_port("");
  REQUIRE_FALSE(empty.ok());
  CHECK(empty.error().kind == ErrorKind::invalid_argument);
}

TEST_CASE_METHOD(PtyFixture, "bad serial options are refused before the port is touched") {
  SerialOptions zero;
  zero.baud = 0;
  auto r = open_serial_port(pty.slave_path, zero);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == ErrorKind::invalid_argument);
  CHECK_THAT(r.error().message, Catch::Contains("baud"));

  for (int bad : {0, 256, -1}) {
    SerialOptions o;
    o.ftdi_latency_ms = bad;
    auto b = open_serial_port(pty.slave_path, o);
    REQUIRE_FALSE(b.ok());
    CHECK(b.error().kind == ErrorKind::invalid_argument);
    CHECK_THAT(b.error().message, Catch::Contains("ftdi_latency_ms"));
  }
}

TEST_CASE_METHOD(PtyFixture,
                 "an FTDI latency timer asked of a pty is unsupported, naming the port") {
  SerialOptions o;
  o.ftdi_latency_ms = 1;
  auto r = open_serial_port(pty.slave_path, o);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == ErrorKind::unsupported);
  CHECK_THAT(r.error().message, Catch::Contains(pty.slave_path) && Catch::Contains("FTDI"));
  auto l = ftdi_latency_timer_ms(pty.slave_path);
  REQUIRE_FALSE(l.ok());
  CHECK(l.error().kind == ErrorKind::unsupported);
}
