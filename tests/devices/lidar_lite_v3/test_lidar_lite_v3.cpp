// The driver against the register-level simulator on the mock bus: register sequences are
// checked on the bus log, behaviour through the simulator's test face.
#include <catch2/catch.hpp>
#include <cmath>
#include <future>
#include <numeric>

#include "swarmloc/hal/mock/mock_gpio.hpp"
#include "swarmloc/hal/mock/mock_i2c.hpp"
#include "swarmloc/lidar_lite_v3/lidar_lite_v3.hpp"
#include "swarmloc/lidar_lite_v3/sim/lidar_lite_v3_sim.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;
using hal::ErrorKind;
using hal::mock::MockGpioLine;
using hal::mock::MockI2cBus;
using lidar::InvalidReason;
using lidar::LidarConfig;
using lidar::LidarLiteV3;
using lidar::Preset;
using lidar::sim::Fault;
using lidar::sim::FaultKind;
using lidar::sim::LidarLiteV3Sim;
using lidar::sim::UnitModel;

namespace {

// One fixture per case: a fresh clock, bus, power line and simulator.
struct Rig {
  hal::ManualClock clock;
  MockI2cBus bus{clock};
  MockGpioLine power{clock, "POWER_EN"};
  LidarLiteV3Sim sim{clock, 0xbeef, 7};
  Rig() {
    sim.follow_power_line(power);
    sim.set_unit_model(
        UnitModel{0.1, 0.0, hal::InterpolatedTable(0.0)});  // noiseless unless a case says so
    bus.attach(sim);
  }
  std::vector<std::string> log() const { return bus.log_strings(); }
};

bool contains(const std::vector<std::string>& log, const std::string& s) {
  return std::find(log.begin(), log.end(), s) != log.end();
}

}  // namespace

TEST_CASE(
    "lidar: a measurement is command burst, STATUS polls, 2-byte read from 0x8f, all "
    "STOP-separated") {
  Rig r;
  r.sim.set_true_range_mm(3000);
  LidarLiteV3 dev(r.bus, r.clock);
  r.bus.clear_log();
  auto m = dev.measure(true);
  REQUIRE(m.ok());
  CHECK(m->valid);
  CHECK(m->distance_cm == 300);
  CHECK(m->bias_corrected);
  auto log = r.log();
  REQUIRE(log.size() >= 4);
  CHECK(log.front() == "W 62 [00 04] P");
  CHECK(log[1].rfind("W 62 [01] P R 62 [", 0) == 0);
  CHECK(contains(log, "W 62 [8f] P R 62 [01 2c] P"));
  CHECK(log.back().rfind("W 62 [0e] P R 62", 0) == 0);
  for (const auto& t : r.bus.log()) CHECK_FALSE(t.repeated_start);
  CHECK(r.sim.stats().repeated_start_reads == 0);
}

TEST_CASE("lidar: busy polling waits out the simulated acquisition time on the clock") {
  Rig r;
  LidarLiteV3 dev(r.bus, r.clock);
  const auto busy = r.sim.acquisition_time(false);
  const auto t0 = r.clock.now();
  auto m = dev.measure(false);
  REQUIRE(m.ok());
  CHECK(m->time - t0 >= busy);
  CHECK(m->time - t0 < busy + dev.config().busy_poll_interval + 1us);
  // Several polls happened, each STATUS read on its own.
  const auto log = r.log();
  CHECK(std::count(log.begin(), log.end(), "W 62 [01] P R 62 [21] P") >= 5);
}

TEST_CASE(
    "lidar: after the first measurement the driver sleeps the learned busy time and polls only a "
    "few times") {
  Rig r;
  r.sim.set_true_range_mm(2000);
  LidarLiteV3 dev(r.bus, r.clock);
  auto polls_of_next = [&](bool correct) {
    r.bus.clear_log();
    auto m = dev.measure(correct);
    REQUIRE(m.ok());
    CHECK(m->distance_cm >= 200);  // + the receiver bias until the first correction
    CHECK(m->distance_cm <= 202);
    const auto log = r.log();
    return std::count_if(log.begin(), log.end(),
                         [](const std::string& s) { return s.rfind("W 62 [01] P", 0) == 0; });
  };
  const auto first = polls_of_next(false);
  CHECK(first >= 10);
  for (int i = 0; i < 5; ++i) CHECK(polls_of_next(false) <= 4);
  CHECK(polls_of_next(true) >= 10);  // bias-corrected acquisitions are learned separately
  CHECK(polls_of_next(true) <= 4);
  // A preset change forgets the estimate (the acquisition time changes).
  REQUIRE(dev.apply_preset(Preset::maximum_range).ok());
  CHECK(polls_of_next(false) >= 40);
  CHECK(polls_of_next(false) <= 7);  // 10 % of a ~4.9 ms acquisition at 100 us per poll

  LidarConfig plain;
  plain.adaptive_first_poll = false;
  LidarLiteV3 dev2(r.bus, r.clock, plain);
  REQUIRE(dev2.measure(false).ok());
  r.bus.clear_log();
  REQUIRE(dev2.measure(false).ok());
  const auto log = r.log();
  CHECK(std::count_if(log.begin(), log.end(),
                      [](const std::string& s) { return s.rfind("W 62 [01] P", 0) == 0; }) >= 10);
}

namespace {
// A clock whose sleeps overshoot, like a loaded host's clock_nanosleep.
class OvershootClock final : public hal::Clock {
 public:
  explicit OvershootClock(hal::Duration overshoot) : overshoot_(overshoot) {}
  [[nodiscard]] hal::TimePoint now() const override { return inner_.now(); }
  void sleep_until(hal::TimePoint t) override { inner_.advance_to(t + overshoot_); }

 private:
  hal::ManualClock inner_;
  hal::Duration overshoot_;
};
}  // namespace

TEST_CASE("lidar: sleep overshoot does not feed back into ever longer first-poll sleeps") {
  OvershootClock clock(1ms);
  MockI2cBus bus(clock);
  LidarLiteV3Sim sim(clock);
  bus.attach(sim);
  LidarLiteV3 dev(bus, clock);
  for (int i = 0; i < 100; ++i) REQUIRE(dev.measure().ok());
  const auto t0 = clock.now();
  for (int i = 0; i < 100; ++i) REQUIRE(dev.measure().ok());
  const auto per = (clock.now() - t0) / 100;
  // One acquisition plus a few overshooting sleeps; a runaway estimate would reach ~10 ms.
  CHECK(per < sim.acquisition_time(false) + 4ms);
}

TEST_CASE("lidar: bias correction once every 100 measurements by default") {
  Rig r;
  LidarLiteV3 dev(r.bus, r.clock);
  std::vector<bool> corrected;
  for (int i = 0; i < 201; ++i) {
    auto m = dev.measure();
    REQUIRE(m.ok());
    corrected.push_back(m->bias_corrected);
  }
  CHECK(corrected[0]);
  CHECK(corrected[100]);
  CHECK(corrected[200]);
  CHECK(std::count(corrected.begin(), corrected.end(), true) == 3);
  CHECK(dev.stats().bias_corrections == 3);
  CHECK(r.sim.stats().bias_corrections == 3);
}

TEST_CASE("lidar: without the first bias correction the simulated receiver bias shows") {
  Rig r;
  r.sim.set_true_range_mm(2000);
  LidarLiteV3 dev(r.bus, r.clock);
  auto raw = dev.measure(false);
  auto corrected = dev.measure(true);
  REQUIRE(raw.ok());
  REQUIRE(corrected.ok());
  CHECK(corrected->distance_cm == 200);
  CHECK(raw->distance_cm == 202);  // 1.5 cm drift cap, rounded
}

TEST_CASE("lidar: a busy bit that never clears is a timeout, not a reading") {
  Rig r;
  LidarLiteV3 dev(r.bus, r.clock);
  r.sim.inject(Fault{FaultKind::stuck_busy, 0});
  const auto t0 = r.clock.now();
  auto m = dev.measure(false);
  REQUIRE_FALSE(m.ok());
  CHECK(m.error().kind == ErrorKind::timeout);
  CHECK(m.error().message.find("busy") != std::string::npos);
  CHECK(r.clock.now() - t0 >= dev.config().busy_timeout);
  CHECK(r.clock.now() - t0 < dev.config().busy_timeout + 1ms);
  CHECK(dev.stats().failures == 1);
}

TEST_CASE("lidar: invalid readings are classified with their reason") {
  Rig r;
  LidarConfig cfg;
  cfg.min_signal_strength = 40;
  LidarLiteV3 dev(r.bus, r.clock, cfg);

  SECTION("no return beyond range: STATUS invalid-signal, reads 1 cm") {
    r.sim.set_true_range_mm(45000);
    auto m = dev.measure(false);
    REQUIRE(m.ok());
    CHECK_FALSE(m->valid);
    CHECK(m->reason == InvalidReason::invalid_signal);
    CHECK(m->distance_cm == 1);
  }
  SECTION("weak signal strength under the threshold") {
    r.sim.set_true_range_mm(20000);  // strength ~40 at 20 m in the simulator's model
    r.sim.set_true_range_mm(30000);
    auto m = dev.measure(false);
    REQUIRE(m.ok());
    CHECK(m->signal_strength < 40);
    CHECK_FALSE(m->valid);
    CHECK(m->reason == InvalidReason::low_signal_strength);
  }
  SECTION("a valid close reading") {
    r.sim.set_true_range_mm(1500);
    auto m = dev.measure(false);
    REQUIRE(m.ok());
    CHECK(m->valid);
    CHECK(m->reason == InvalidReason::none);
    CHECK(m->signal_strength >= 40);
  }
  CHECK(dev.stats().measurements == 1);
}

TEST_CASE("lidar: a 1 cm reading without the invalid flag is still a weak return") {
  // A bare register file posing as a unit that reports 1 cm with a clean STATUS.
  hal::ManualClock clock;
  MockI2cBus bus(clock);
  hal::mock::RegisterFileTarget fake(0x62, hal::mock::RegisterFileTarget::AutoIncrement::msb_flag);
  fake.set_reg(0x01, 0x20);  // healthy, not busy
  fake.set_reg(0x0f, 0x00);
  fake.set_reg(0x10, 0x01);
  fake.set_reg(0x0e, 0x80);
  bus.attach(fake);
  LidarLiteV3 dev(bus, clock);
  auto m = dev.measure(false);
  REQUIRE(m.ok());
  CHECK(m->distance_cm == 1);
  CHECK_FALSE(m->valid);
  CHECK(m->reason == InvalidReason::weak_return);
  fake.set_reg(0x10, 0x00);  // 0 cm: PX4's "known bad state" reading
  CHECK(dev.measure(false)->reason == InvalidReason::weak_return);
  fake.set_reg(0x10, 0x02);
  fake.set_reg(0x01, 0x00);  // health bit clear
  CHECK(dev.measure(false)->reason == InvalidReason::unhealthy);
  fake.set_reg(0x01, 0x60);  // process error
  CHECK(dev.measure(false)->reason == InvalidReason::process_error);
}

TEST_CASE("lidar: weak-return outliers appear at the configured probability") {
  Rig r;
  r.sim.set_weak_return_probability(0.2);
  LidarLiteV3 dev(r.bus, r.clock);
  int invalid = 0;
  for (int i = 0; i < 500; ++i) {
    auto m = dev.measure();
    REQUIRE(m.ok());
    if (!m->valid) {
      ++invalid;
      CHECK(m->distance_cm == 1);
    }
  }
  CHECK(invalid > 60);
  CHECK(invalid < 140);
  CHECK(dev.stats().invalid == static_cast<std::uint64_t>(invalid));
}

TEST_CASE("lidar: each preset writes its three registers in the manual's order") {
  const std::array<std::array<std::uint8_t, 3>, 6> expected{{{0x80, 0x08, 0x00},
                                                             {0x1d, 0x08, 0x00},
                                                             {0x80, 0x00, 0x00},
                                                             {0xff, 0x08, 0x00},
                                                             {0x80, 0x08, 0x80},
                                                             {0x80, 0x08, 0xb0}}};
  for (std::size_t i = 0; i < 6; ++i) {
    Rig r;
    LidarLiteV3 dev(r.bus, r.clock);
    const Preset p = lidar::all_presets()[i];
    REQUIRE(dev.apply_preset(p).ok());
    char buf[3][24];
    std::snprintf(buf[0], sizeof buf[0], "W 62 [02 %02x] P", expected[i][0]);
    std::snprintf(buf[1], sizeof buf[1], "W 62 [04 %02x] P", expected[i][1]);
    std::snprintf(buf[2], sizeof buf[2], "W 62 [1c %02x] P", expected[i][2]);
    CHECK(r.log() == std::vector<std::string>{buf[0], buf[1], buf[2]});
    CHECK(r.sim.reg(0x02) == expected[i][0]);
    CHECK(r.sim.reg(0x04) == expected[i][1]);
    CHECK(r.sim.reg(0x1c) == expected[i][2]);
  }
}

TEST_CASE("lidar: presets change the simulated acquisition rate like the manual says") {
  Rig r;
  LidarLiteV3 dev(r.bus, r.clock);
  REQUIRE(dev.apply_preset(Preset::balanced).ok());
  const auto balanced = r.sim.acquisition_time(false);
  REQUIRE(dev.apply_preset(Preset::short_range_high_speed).ok());
  const auto fast = r.sim.acquisition_time(false);
  REQUIRE(dev.apply_preset(Preset::maximum_range).ok());
  const auto slow = r.sim.acquisition_time(false);
  CHECK(1s / balanced >= 270);  // "270 Hz typical"
  CHECK(1s / fast > 1000);
  CHECK(slow > balanced);
}

TEST_CASE("lidar: preset names parse, unknown names are refused with the list") {
  CHECK(*lidar::parse_preset("maximum-range") == Preset::maximum_range);
  CHECK(*lidar::parse_preset("default") == Preset::balanced);
  CHECK(*lidar::parse_preset("5") == Preset::low_sensitivity);
  auto bad = lidar::parse_preset("turbo");
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().message.find("turbo") != std::string::npos);
  CHECK(bad.error().message.find("high-sensitivity") != std::string::npos);
  CHECK_FALSE(lidar::parse_preset("6").ok());
}

TEST_CASE("lidar: probe reads STATUS, serial and versions") {
  Rig r;
  LidarLiteV3 dev(r.bus, r.clock);
  auto p = dev.probe();
  REQUIRE(p.ok());
  CHECK(p->unit_id == 0xbeef);
  CHECK(p->status.healthy());
  CHECK_FALSE(p->status.busy());
  CHECK(contains(r.log(), "W 62 [96] P R 62 [be ef] P"));
}

TEST_CASE("lidar: probe talks to the configured address without initializing") {
  Rig r;
  LidarConfig cfg;
  cfg.address = 0x66;
  LidarLiteV3 dev(r.bus, r.clock, cfg);
  CHECK(dev.address() == 0x66);
  CHECK_FALSE(dev.probe().ok());  // the unit is still at 0x62
  REQUIRE(dev.initialize().ok());
  CHECK(dev.probe().ok());
}

TEST_CASE("lidar: probe of an empty address names the bus") {
  hal::ManualClock clock;
  MockI2cBus bus(clock, "empty");
  LidarLiteV3 dev(bus, clock);
  auto p = dev.probe();
  REQUIRE_FALSE(p.ok());
  CHECK(p.error().kind == ErrorKind::nack);
  CHECK(p.error().message.find("empty") != std::string::npos);
}

TEST_CASE("lidar: address change follows the serial-number procedure") {
  Rig r;
  LidarLiteV3 dev(r.bus, r.clock);
  REQUIRE(dev.change_address(0x44, true).ok());
  CHECK(r.log() == std::vector<std::string>{
                       "W 62 [96] P R 62 [be ef] P",
                       "W 62 [18 be] P",
                       "W 62 [19 ef] P",
                       "W 62 [1a 44] P",
                       "W 62 [1e 00] P",
                       "W 44 [1e 08] P",
                   });
  CHECK(dev.address() == 0x44);
  CHECK(r.sim.acknowledges(0x44));
  CHECK_FALSE(r.sim.acknowledges(0x62));
  auto m = dev.measure();
  REQUIRE(m.ok());
  CHECK(m->valid);
}

TEST_CASE("lidar: keeping the default address answers both") {
  Rig r;
  LidarLiteV3 dev(r.bus, r.clock);
  REQUIRE(dev.change_address(0x50, false).ok());
  CHECK(r.sim.acknowledges(0x50));
  CHECK(r.sim.acknowledges(0x62));
}

TEST_CASE("lidar: odd or out-of-range addresses are refused before touching the bus") {
  Rig r;
  LidarLiteV3 dev(r.bus, r.clock);
  auto s = dev.change_address(0x63);
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().kind == ErrorKind::invalid_argument);
  CHECK(s.error().message.find("0x63") != std::string::npos);
  CHECK_FALSE(dev.change_address(0x7a).ok());
  CHECK(r.log().empty());
  LidarConfig cfg;
  cfg.address = 0x45;
  CHECK_FALSE(lidar::validate(cfg).ok());
}

TEST_CASE("lidar: two units on one bus are separated by powering one at a time") {
  hal::ManualClock clock;
  MockI2cBus bus(clock);
  MockGpioLine p1(clock, "EN1"), p2(clock, "EN2");
  LidarLiteV3Sim s1(clock, 0x1111, 1), s2(clock, 0x2222, 2);
  s1.follow_power_line(p1);
  s2.follow_power_line(p2);
  bus.attach(s1);
  bus.attach(s2);
  REQUIRE(p2.set_active(false).ok());  // hold unit 2 off while unit 1 moves
  LidarConfig c1;
  c1.address = 0x64;
  LidarLiteV3 d1(bus, clock, c1, &p1);
  REQUIRE(d1.initialize().ok());
  LidarConfig c2;
  c2.address = 0x66;
  LidarLiteV3 d2(bus, clock, c2, &p2);
  REQUIRE(d2.initialize().ok());
  s1.set_true_range_mm(1000);
  s2.set_true_range_mm(4000);
  auto m1 = d1.measure();
  auto m2 = d2.measure();
  REQUIRE(m1.ok());
  REQUIRE(m2.ok());
  CHECK(m1->distance_cm == 100);
  CHECK(m2->distance_cm == 400);
  CHECK(d1.probe()->unit_id == 0x1111);
  CHECK(d2.probe()->unit_id == 0x2222);
}

TEST_CASE(
    "lidar: reset returns the unit to its defaults and the driver re-applies its configuration") {
  Rig r;
  LidarConfig cfg;
  cfg.preset = Preset::maximum_range;
  cfg.address = 0x48;
  LidarLiteV3 dev(r.bus, r.clock, cfg);
  REQUIRE(dev.initialize().ok());
  CHECK(r.sim.reg(0x02) == 0xff);
  const auto t0 = r.clock.now();
  REQUIRE(dev.reset().ok());
  CHECK(r.clock.now() - t0 >= 22ms);
  CHECK(r.sim.stats().resets == 1);
  CHECK(r.sim.reg(0x02) == 0xff);
  CHECK(dev.address() == 0x48);
  CHECK(r.sim.acknowledges(0x48));
}

TEST_CASE("lidar: recovery after a lock-up power-cycles, re-applies config and address, resumes") {
  Rig r;
  LidarConfig cfg;
  cfg.address = 0x52;
  cfg.preset = Preset::short_range_high_speed;
  cfg.failures_before_recovery = 3;
  LidarLiteV3 dev(r.bus, r.clock, cfg, &r.power);
  REQUIRE(dev.initialize().ok());
  std::vector<lidar::RecoveryEvent> events;
  dev.set_recovery_listener([&](const lidar::RecoveryEvent& e) { events.push_back(e); });
  r.sim.set_true_range_mm(2500);
  r.sim.inject(Fault{FaultKind::hang_after, 5});
  int good_before = 0, failures = 0, good_after = 0;
  for (int i = 0; i < 20; ++i) {
    auto m = dev.measure();
    if (!m) {
      ++failures;
      CHECK(good_after == 0);  // no reading taken before the lock-up is handed out after it
      continue;
    }
    CHECK(m->distance_cm == 250);
    (events.empty() ? good_before : good_after)++;
  }
  CHECK(good_before == 5);
  CHECK(failures == 3);
  CHECK(good_after == 12);
  REQUIRE(events.size() == 1);
  CHECK(events[0].kind == lidar::RecoveryEvent::Kind::power_cycle);
  CHECK(events[0].succeeded);
  CHECK(dev.stats().recoveries == 1);
  CHECK(r.sim.stats().power_ups == 1);
  // The power line went low, then high again, at least power_off_time apart.
  auto edges = r.power.edges();
  auto low = std::find_if(edges.begin(), edges.end(), [](auto& e) { return !e.level; });
  REQUIRE(low != edges.end());
  auto high = std::find_if(low, edges.end(), [](auto& e) { return e.level; });
  REQUIRE(high != edges.end());
  CHECK(high->time - low->time >= cfg.power_off_time);
  // Address and preset are back.
  CHECK(r.sim.acknowledges(0x52));
  CHECK_FALSE(r.sim.acknowledges(0x62));
  CHECK(r.sim.reg(0x02) == 0x1d);
  CHECK_FALSE(r.sim.locked_up());
}

TEST_CASE("lidar: the first measurement after a recovery is bias-corrected") {
  Rig r;
  LidarConfig cfg;
  cfg.failures_before_recovery = 1;
  LidarLiteV3 dev(r.bus, r.clock, cfg, &r.power);
  REQUIRE(dev.initialize().ok());
  for (int i = 0; i < 10; ++i) REQUIRE(dev.measure().ok());
  r.sim.inject(Fault{FaultKind::hang_after, 0});
  REQUIRE_FALSE(dev.measure().ok());
  auto m = dev.measure();
  REQUIRE(m.ok());
  CHECK(m->bias_corrected);
}

namespace {

// A recovery listener that calls back into the driver (dev.stats()), as a logger that
// reports the totals would. The call runs on another thread with a bounded wait: a driver
// that called its listener while holding its own lock would block that call (the wait times
// out and the case fails) instead of deadlocking the test on its own thread.
struct StatsFromListener {
  explicit StatsFromListener(LidarLiteV3& d) : dev(d) {}
  LidarLiteV3& dev;
  std::future<lidar::LidarStats> pending;  // outlives the listener call
  int calls = 0;
  bool answered = false;
  std::uint64_t recoveries_seen = 0;

  void listen() {
    dev.set_recovery_listener([this](const lidar::RecoveryEvent&) {
      ++calls;
      pending = std::async(std::launch::async, [this] { return dev.stats(); });
      answered = pending.wait_for(2s) == std::future_status::ready;
      if (answered) recoveries_seen = pending.get().recoveries;
    });
  }
};

}  // namespace

TEST_CASE("lidar: the recovery listener runs unlocked and may call stats() (measure path)") {
  Rig r;
  LidarConfig cfg;
  cfg.failures_before_recovery = 1;
  LidarLiteV3 dev(r.bus, r.clock, cfg, &r.power);
  REQUIRE(dev.initialize().ok());
  StatsFromListener probe(dev);
  probe.listen();
  r.sim.inject(Fault{FaultKind::hang_after, 0});
  REQUIRE_FALSE(dev.measure().ok());
  REQUIRE(probe.calls == 1);
  CHECK(probe.answered);
  CHECK(probe.recoveries_seen == 1);  // the event is handed out after the stats are updated
  CHECK(dev.measure().ok());
}

TEST_CASE("lidar: the recovery listener runs unlocked and may call stats() (power_cycle)") {
  Rig r;
  LidarLiteV3 dev(r.bus, r.clock, {}, &r.power);
  REQUIRE(dev.initialize().ok());
  StatsFromListener probe(dev);
  probe.listen();
  REQUIRE(dev.power_cycle("test").ok());
  REQUIRE(probe.calls == 1);
  CHECK(probe.answered);
  CHECK(probe.recoveries_seen == 1);
}

TEST_CASE("lidar: without a power line, recovery falls back to a reset command") {
  Rig r;
  LidarConfig cfg;
  cfg.failures_before_recovery = 2;
  LidarLiteV3 dev(r.bus, r.clock, cfg);
  r.sim.inject(Fault{FaultKind::stuck_busy, 0});
  REQUIRE_FALSE(dev.measure().ok());
  REQUIRE_FALSE(dev.measure().ok());
  auto ev = dev.recoveries();
  REQUIRE(ev.size() == 1);
  CHECK(ev[0].kind == lidar::RecoveryEvent::Kind::reset);
  CHECK(ev[0].succeeded);
  CHECK(dev.measure().ok());
}

TEST_CASE("lidar: a failed recovery is logged as failed and tried again later") {
  Rig r;
  LidarConfig cfg;
  cfg.failures_before_recovery = 2;
  LidarLiteV3 dev(r.bus, r.clock, cfg);  // no power line: reset cannot reach a hung unit
  r.sim.inject(Fault{FaultKind::hang_after, 0});
  for (int i = 0; i < 4; ++i) REQUIRE_FALSE(dev.measure().ok());
  auto ev = dev.recoveries();
  REQUIRE(ev.size() == 2);
  CHECK_FALSE(ev[0].succeeded);
  CHECK(ev[0].cause.find("nack") != std::string::npos);
  CHECK_FALSE(ev[0].detail.empty());
}

TEST_CASE("lidar: occasional NACKs on reads are retried, without retries they are failures") {
  Rig r;
  r.sim.inject(Fault{FaultKind::nack_every, 7});
  LidarConfig cfg;
  cfg.failures_before_recovery = 1000;

  SECTION("with the default retries every acquisition started gives its measurement") {
    LidarLiteV3 dev(r.bus, r.clock, cfg);
    int failed = 0;
    for (int i = 0; i < 30; ++i) {
      auto m = dev.measure();
      // A NACKed acquisition command is not retried (a retry could restart an acquisition
      // already under way); everything else is, so the only failures are those writes.
      if (!m) {
        ++failed;
        CHECK(m.error().message.find("writing") != std::string::npos);
      }
    }
    const auto acquisitions = r.sim.stats().acquisitions;
    INFO(failed << " failed, " << acquisitions << " acquisitions, " << r.sim.stats().nacks
                << " NACKs");
    CHECK(dev.stats().measurements == acquisitions);  // every read NACK was retried
    CHECK(dev.stats().measurements + static_cast<std::uint64_t>(failed) == 30);
    CHECK(failed <
          12);  // one transaction in 7 NACKed, the command being one of ~3-4 per measurement
    CHECK(r.sim.stats().nacks > 20);
  }
  SECTION("with no retries they fail, and are counted") {
    cfg.read_retries = 0;
    LidarLiteV3 dev(r.bus, r.clock, cfg);
    int failed = 0;
    for (int i = 0; i < 30; ++i) failed += dev.measure() ? 0 : 1;
    CHECK(failed > 20);
    CHECK(dev.stats().failures == static_cast<std::uint64_t>(failed));
  }
}

TEST_CASE("lidar: a repeated-START read gets zeros from the simulated unit") {
  Rig r;
  std::array<std::uint8_t, 2> out{};
  hal::I2cDevice sr(r.bus, 0x62, hal::I2cFraming::repeated_start, 1ms);
  REQUIRE(sr.read_registers(0x96, out).ok());
  CHECK(out == std::array<std::uint8_t, 2>{0, 0});
  CHECK(r.sim.stats().repeated_start_reads == 1);
}

TEST_CASE("lidar: while powered off or starting up the unit NACKs") {
  Rig r;
  LidarLiteV3 dev(r.bus, r.clock);
  REQUIRE(r.power.set_active(false).ok());
  CHECK_FALSE(dev.probe().ok());
  REQUIRE(r.power.release().ok());  // internal pull-up powers it
  CHECK(r.sim.powered());
  CHECK_FALSE(dev.probe().ok());  // still starting up
  r.clock.advance(22ms);
  CHECK(dev.probe().ok());
}

TEST_CASE("lidar: simulated noise follows the unit model (k, b, sigma)") {
  Rig r;
  // Sensor 1's line (§3.4.2.1) with a σ table the twin interpolates: 2.052 cm at 3052 mm.
  r.sim.set_unit_model(
      UnitModel{0.1007, 2.6578, *hal::InterpolatedTable::create({{2000.0, 1.0}, {4000.0, 3.0}})});
  r.sim.set_true_range_mm(3052.0);
  LidarLiteV3 dev(r.bus, r.clock);
  std::vector<double> v;
  for (int i = 0; i < 400; ++i) {
    auto m = dev.measure(true);
    REQUIRE(m.ok());
    v.push_back(m->distance_cm);
  }
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  double ss = 0;
  for (double x : v) ss += (x - mean) * (x - mean);
  const double sd = std::sqrt(ss / (v.size() - 1));
  CHECK(mean == Approx(0.1007 * 3052.0 + 2.6578).margin(0.4));
  CHECK(sd == Approx(2.052).margin(0.35));
}

TEST_CASE("lidar: velocity and signal strength registers are read") {
  Rig r;
  LidarLiteV3 dev(r.bus, r.clock);
  r.sim.set_true_range_mm(2000);
  REQUIRE(dev.measure(true).ok());
  r.sim.set_true_range_mm(2500);
  REQUIRE(dev.measure(true).ok());
  auto v = dev.read_velocity_cm();
  REQUIRE(v.ok());
  CHECK(*v == 50);
  auto s = dev.read_signal_strength();
  REQUIRE(s.ok());
  CHECK(*s > 100);
}

TEST_CASE("lidar: config validation names the field") {
  LidarConfig c;
  c.bias_correction_period = 0;
  auto s = lidar::validate(c);
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().message.find("bias_correction_period") != std::string::npos);
  c = {};
  c.failures_before_recovery = 0;
  CHECK(lidar::validate(c).error().message.find("failures_before_recovery") != std::string::npos);
}
