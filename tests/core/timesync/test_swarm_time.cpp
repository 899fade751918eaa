// The unit's swarm-time client against the base's TimeServer over an in-process bus that
// models the network, each side on its own clock; and the system-clock source.
#include <catch2/catch.hpp>

#include <cmath>

#include "swarmloc/hal/mapped_clock.hpp"
#include "swarmloc/timesync/swarm_time.hpp"
#include "swarmloc/timesync/time_server.hpp"
#include "swarmloc/transport/in_process.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;

namespace {

// Another machine's clock: the world's plus a fixed offset.
hal::MappedClock offset_clock(const hal::ManualClock& world, hal::Duration offset) {
  return hal::MappedClock(world, [offset](hal::TimePoint t) { return t + offset; });
}

struct Link {
  hal::ManualClock world{hal::TimePoint{20000s}};
  std::shared_ptr<transport::InProcessBus> bus = transport::InProcessBus::create();
  hal::MappedClock unit_clock = offset_clock(
      world, -std::chrono::duration_cast<hal::Duration>(3h));  // booted 3 h after the base
  std::unique_ptr<transport::InProcessEndpoint> unit_ep = bus->connect("S1", 4096, &unit_clock);
  std::vector<std::string> notices;
  timesync::InBandTimeSync sync{
      {}, "S1", 5, *unit_ep, unit_clock, [this](const std::string& n) { notices.push_back(n); }};

  Link() {
    bus->set_network(world, transport::LinkModel{0.008, 0.004, 0.0, 0.2, 3});
    REQUIRE(sync.subscribe().ok());
  }
  void run(hal::Duration d, transport::Transport& base) {
    const auto until = world.now() + d;
    while (world.now() < until) {
      bus->release_due();
      base.poll(0ms);
      unit_ep->poll(0ms);
      (void)sync.step(unit_clock.now());
      world.advance(1ms);
    }
  }
  [[nodiscard]] double error_s(const hal::Clock& base_clock) const {
    return *sync.to_swarm(unit_clock.now()) - timesync::seconds_of(base_clock.now());
  }
};

}  // namespace

TEST_CASE(
    "a unit 3 h behind the base syncs over an 8 +- 4 ms link within seconds, and the base sees its "
    "report") {
  Link link;
  auto base_ep = link.bus->connect("base", 4096, &link.world);
  timesync::TimeServer server(*base_ep, link.world, 77);
  REQUIRE(server.start().ok());
  CHECK(link.sync.state(link.unit_clock.now()) == timesync::SyncState::waiting);
  CHECK_THAT(link.sync.describe(link.unit_clock.now()),
             Catch::Contains("waiting for time sync with base"));
  link.run(3s, *base_ep);
  REQUIRE(link.sync.state(link.unit_clock.now()) == timesync::SyncState::synced);
  link.run(20s, *base_ep);
  CHECK(std::abs(link.error_s(link.world)) < 1e-3);
  const auto r = link.sync.report(link.unit_clock.now());
  CHECK(r.offset_s == Approx(3 * 3600.0).margin(1e-3));
  CHECK(r.rtt_s == Approx(0.016).margin(0.009));
  CHECK_THAT(link.sync.describe(link.unit_clock.now()), Catch::Contains("time synced with base"));
  REQUIRE(server.units().count("S1"));
  CHECK(server.units().at("S1").report.synced);
  CHECK(server.replies() == link.sync.counters().replies);
}

TEST_CASE(
    "a base restart (a new epoch, another clock) is detected and the unit re-syncs to the new "
    "base") {
  Link link;
  {
    auto base_ep = link.bus->connect("base", 4096, &link.world);
    timesync::TimeServer server(*base_ep, link.world, 77);
    REQUIRE(server.start().ok());
    link.run(10s, *base_ep);
    REQUIRE(link.sync.state(link.unit_clock.now()) == timesync::SyncState::synced);
  }
  // The base comes back on a machine whose clock is 500 s ahead of the first one's.
  hal::MappedClock base2_clock = offset_clock(link.world, 500s);
  auto base2_ep = link.bus->connect("base", 4096, &base2_clock);
  timesync::TimeServer server2(*base2_ep, base2_clock, 78);
  REQUIRE(server2.start().ok());
  link.run(10s, *base2_ep);
  CHECK(link.sync.counters().base_restarts == 1);
  REQUIRE(link.notices.size() == 1);
  CHECK_THAT(link.notices[0], Catch::Contains("base restarted"));
  REQUIRE(link.sync.state(link.unit_clock.now()) == timesync::SyncState::synced);
  CHECK(std::abs(link.error_s(base2_clock)) < 1e-3);
}

TEST_CASE("no base: the unit keeps asking, stays unsynced and says it has had no reply") {
  Link link;
  auto idle = link.bus->connect("nobody");
  link.run(5s, *idle);
  CHECK(link.sync.counters().requests >= 10);
  CHECK(link.sync.state(link.unit_clock.now()) == timesync::SyncState::waiting);
  CHECK_FALSE(link.sync.to_swarm(link.unit_clock.now()));
  CHECK_THAT(link.sync.describe(link.unit_clock.now()), Catch::Contains("no reply yet to"));
}

TEST_CASE(
    "replies are refused from a base that does not know the unit, and go stale when the base goes "
    "silent") {
  Link link;
  auto base_ep = link.bus->connect("base", 4096, &link.world);
  timesync::TimeServer stranger(*base_ep, link.world, 9,
                                [](const std::string& id) { return id == "S9"; });
  REQUIRE(stranger.start().ok());
  link.run(2s, *base_ep);
  CHECK(stranger.unknown() > 0);
  CHECK(stranger.replies() == 0);
  CHECK(link.sync.state(link.unit_clock.now()) == timesync::SyncState::waiting);
}

TEST_CASE("an accepted fit goes stale after stale_after_s without a good reply") {
  Link link;
  {
    auto base_ep = link.bus->connect("base", 4096, &link.world);
    timesync::TimeServer server(*base_ep, link.world, 77);
    REQUIRE(server.start().ok());
    link.run(5s, *base_ep);
  }
  REQUIRE(link.sync.state(link.unit_clock.now()) == timesync::SyncState::synced);
  auto idle = link.bus->connect("nobody");
  link.run(61s, *idle);
  CHECK(link.sync.state(link.unit_clock.now()) == timesync::SyncState::stale);
  CHECK_THAT(link.sync.describe(link.unit_clock.now()), Catch::Contains("stale"));
}

TEST_CASE(
    "time source system: swarm time is the realtime clock, only while the kernel reports it "
    "synchronized") {
  hal::ManualClock local{hal::TimePoint{100s}};
  hal::ManualClock realtime{hal::TimePoint{1'700'000'000s}};
  timesync::KernelClock k;
  timesync::TimeSyncConfig cfg;
  cfg.source = timesync::TimeSource::system;
  cfg.max_error_ms = 50;
  timesync::SystemTimeSource src(cfg, local, realtime,
                                 [&]() -> hal::Result<timesync::KernelClock> { return k; });
  (void)src.step(local.now());
  CHECK(src.state(local.now()) == timesync::SyncState::waiting);
  CHECK_THAT(src.describe(local.now()), Catch::Contains("unsynchronized"));
  k = {true, 0.2, 0.001, 12.0};  // locked, but its bound is 200 ms
  local.advance(1s);
  realtime.advance(1s);
  (void)src.step(local.now());
  CHECK(src.state(local.now()) == timesync::SyncState::waiting);
  CHECK_THAT(src.describe(local.now()), Catch::Contains("max error"));
  k = {true, 0.010, 0.0005, 12.0};
  local.advance(1s);
  realtime.advance(1s);
  (void)src.step(local.now());
  REQUIRE(src.state(local.now()) == timesync::SyncState::synced);
  // 0.5 s before local now is 0.5 s before realtime now.
  CHECK(*src.to_swarm(local.now() - 500ms) == Approx(1'700'000'001.5).margin(1e-6));
  CHECK(src.report(local.now()).drift_ppm == 12.0);
}
