// The driver through the real termios backend against the simulator on a pseudo-terminal:
// every instruction, the exclusive open, timeouts and a babbling line in real time.
#include <catch2/catch.hpp>

#include <atomic>
#include <thread>

#include "swarmloc/dynamixel/bus.hpp"
#include "swarmloc/dynamixel/control_table.hpp"
#include "swarmloc/dynamixel/sim/sim_bus.hpp"
#include "swarmloc/dynamixel/sim/sim_server.hpp"
#include "swarmloc/dynamixel/xl430.hpp"
#include "swarmloc/hal/linux/serial_port.hpp"

using namespace swarmloc::dxl;
using namespace std::chrono_literals;
using swarmloc::hal::ErrorKind;
using swarmloc::hal::SystemClock;
namespace sys = swarmloc::hal::sys;

namespace {

constexpr std::uint32_t kBaud = 1'000'000;

struct PtyFixture {
  SystemClock& clock = SystemClock::instance();
  sim::SimBus sim;
  sys::PtyPair pty;
  std::unique_ptr<sim::SimServer> server;
  std::unique_ptr<swarmloc::hal::ByteStream> port;
  std::unique_ptr<Bus> bus;

  explicit PtyFixture(std::vector<std::uint8_t> ids = {1, 2}) {
    for (auto id : ids) {
      auto& s = sim.add(id);
      s.poke(reg::baud_rate.address, 1, *code_from_baud(kBaud));
      s.poke(reg::return_delay_time.address, 1, 0);
    }
    auto p = sys::open_pty_master();
    REQUIRE(p.ok());
    pty = std::move(*p);
    server = std::make_unique<sim::SimServer>(sim, *pty.master, clock);
    server->start();
    auto sp = sys::open_serial_port(pty.slave_path, {kBaud, true, std::nullopt});
    REQUIRE(sp.ok());
    port = std::move(*sp);
    BusOptions o;
    o.baud = kBaud;
    o.max_return_delay = 0us;
    // A loaded CI machine may not schedule the simulator thread at once.
    o.margin = 200ms;
    bus = std::make_unique<Bus>(*port, clock, o);
  }
  ~PtyFixture() { server->stop(); }
};

std::vector<std::uint8_t> le32(std::uint32_t v) {
  std::vector<std::uint8_t> b;
  put_le(b, v, 4);
  return b;
}

}  // namespace

TEST_CASE("pty: ping, scan, read and write through termios") {
  PtyFixture f;
  auto p = f.bus->ping(1);
  REQUIRE(p.ok());
  CHECK(p->model == 1060);
  auto s = f.bus->scan(5);
  REQUIRE(s.ok());
  REQUIRE(s->size() == 2);
  CHECK((*s)[1].id == 2);
  REQUIRE(f.bus->write(2, reg::goal_position.address, le32(3210))->ok());
  auto r = f.bus->read(2, reg::goal_position.address, 4);
  REQUIRE(r.ok());
  CHECK(r->value() == 3210);
}

TEST_CASE("pty: reg write, action, reboot, factory reset and clear") {
  PtyFixture f;
  REQUIRE(f.bus->reg_write(1, reg::led.address, std::vector<std::uint8_t>{1})->ok());
  CHECK(f.sim.servo(1)->peek(reg::led.address, 1) == 0);
  REQUIRE(f.bus->action(1)->ok());
  CHECK(f.sim.servo(1)->peek(reg::led.address, 1) == 1);
  f.sim.servo(1)->set_boot_time(0ms);
  REQUIRE(f.bus->reboot(1)->ok());
  CHECK(f.sim.servo(1)->peek(reg::led.address, 1) == 0);
  f.sim.servo(2)->set_boot_time(0ms);
  REQUIRE(f.bus->factory_reset(2, ResetMode::keep_id_and_baud)->ok());
  CHECK(f.sim.servo(2)->peek(reg::return_delay_time.address, 1) == 250);
  f.sim.servo(1)->set_present_position_steps(4096 + 7);
  REQUIRE(f.bus->clear_multi_turn(1)->ok());
  CHECK(f.sim.servo(1)->present_position_steps() == 7);
}

TEST_CASE("pty: sync read, fast sync read, bulk read, sync write and bulk write") {
  PtyFixture f({1, 2, 3});
  const SyncWriteItem sw[] = {{1, le32(100)}, {2, le32(200)}, {3, le32(300)}};
  REQUIRE(f.bus->sync_write(reg::goal_position.address, 4, sw).ok());
  const std::uint8_t ids[] = {1, 2, 3};
  auto r = f.bus->sync_read(reg::goal_position.address, 4, ids);
  REQUIRE(r.ok());
  CHECK((*r)[0].reply->value() == 100);
  CHECK((*r)[2].reply->value() == 300);
  auto fr = f.bus->fast_sync_read(reg::goal_position.address, 4, ids);
  REQUIRE(fr.ok());
  CHECK((*fr)[1].reply->value() == 200);
  const BulkWriteItem bw[] = {{1, reg::led.address, {1}},
                              {3, reg::goal_position.address, le32(333)}};
  REQUIRE(f.bus->bulk_write(bw).ok());
  const BulkReadItem br[] = {{1, reg::led.address, 1}, {3, reg::goal_position.address, 4}};
  auto b = f.bus->bulk_read(br);
  REQUIRE(b.ok());
  CHECK((*b)[0].reply->value() == 1);
  CHECK((*b)[1].reply->value() == 333);
}

TEST_CASE("pty: a missing servo times out within the computed deadline") {
  PtyFixture f;
  BusOptions o = f.bus->options();
  o.retries = 0;
  o.margin = 5ms;
  f.bus->set_options(o);
  const auto t0 = f.clock.now();
  auto p = f.bus->ping(42);
  const auto waited = f.clock.now() - t0;
  REQUIRE_FALSE(p.ok());
  CHECK(p.error().kind == ErrorKind::timeout);
  const auto window = f.bus->reply_window(10, 16, 1);
  CHECK(waited >= window);
  CHECK(waited < window + 30ms);  // scheduling slack only; the SDK would take ~34 ms
}

TEST_CASE("pty: corrupted and dropped replies are retried") {
  PtyFixture f;
  f.sim.servo(1)->set_present_position_steps(1500);
  f.sim.servo(1)->inject({sim::FaultKind::corrupt, 1});
  f.sim.servo(1)->inject({sim::FaultKind::drop, 1});
  auto r = f.bus->read(1, reg::present_position.address, 4);
  REQUIRE(r.ok());
  CHECK(r->value() == 1500);
  CHECK(f.bus->stats().retries == 2);
}

TEST_CASE("pty: the port is opened exclusively") {
  PtyFixture f;
  auto second = sys::open_serial_port(f.pty.slave_path, {kBaud, true, std::nullopt});
  REQUIRE_FALSE(second.ok());
  CHECK(second.error().kind == ErrorKind::busy);
}

TEST_CASE("pty: a babbling line cannot stretch the deadline") {
  PtyFixture f(std::vector<std::uint8_t>{});
  BusOptions o = f.bus->options();
  o.retries = 0;
  o.margin = 5ms;
  f.bus->set_options(o);
  f.server->stop();  // the test thread owns the master now
  std::atomic<bool> stop{false};
  std::thread babbler([&] {
    const std::vector<std::uint8_t> junk(64, 0x42);
    while (!stop) {
      (void)f.pty.master->write(junk);
      std::this_thread::sleep_for(100us);  // ~640 kB/s: far more than a 1 Mbit/s line
    }
  });
  const auto t0 = f.clock.now();
  auto p = f.bus->ping(1);
  const auto waited = f.clock.now() - t0;
  stop = true;
  babbler.join();
  REQUIRE_FALSE(p.ok());
  CHECK(p.error().kind == ErrorKind::timeout);
  CHECK(waited < f.bus->reply_window(10, 16, 1) + 30ms);
}

TEST_CASE("pty: the Xl430 driver works end to end") {
  PtyFixture f({1});
  Xl430 x(*f.bus, 1);
  REQUIRE(x.probe().ok());
  REQUIRE(x.set_torque(true).ok());
  CHECK_FALSE(x.set("id", 3).ok());
  REQUIRE(x.set_goal_position_steps(2500).ok());
  CHECK(*x.goal_position_steps() == 2500);
}
