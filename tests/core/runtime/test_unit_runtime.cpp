// The unit runtime on simulated devices (the real XL430 and LIDAR-Lite drivers on their twins,
// the camera rendering a small world): lifecycle, schedule discipline, measurement content.
#include <catch2/catch.hpp>

#include <cmath>

#include "support/sim_world.hpp"
#include "swarmloc/harness/harness.hpp"
#include "swarmloc/harness/sim_devices.hpp"
#include "swarmloc/runtime/unit_runtime.hpp"
#include "swarmloc/sim/world.hpp"
#include "swarmloc/timesync/time_server.hpp"
#include "swarmloc/transport/in_process.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;

namespace {

sim::World small_world() {
  sim::World w;
  sim::UnitSpec u;
  u.id = "S1";
  u.pose = {0, 0, 0.1};
  u.noise = *sim::noise_preset("thesis-S2");
  u.noise.servo_zero_step = 2052;
  u.known = true;
  u.look.top = *sim::colour_by_name("cyan");
  u.look.bottom = *sim::colour_by_name("magenta");
  REQUIRE(w.add_unit(u).ok());
  test::add_landmark(w, "L1", {3000, 600}, "red", "blue");
  return w;
}

struct Collecting {
  std::vector<std::string> lines;
  runtime::LogSink sink() {
    return [this](runtime::LogLevel, std::string_view who, std::string_view line) {
      lines.push_back(std::string(who) + ": " + std::string(line));
    };
  }
  bool has(std::string_view s) const {
    return std::any_of(lines.begin(), lines.end(),
                       [&](const std::string& l) { return l.find(s) != std::string::npos; });
  }
};

// One runtime on its own bus (no base station): the test plays the base.
struct Rig {
  sim::World world = small_world();
  harness::SimUnitDevices dev{world, *world.unit("S1"), 10.0, 5};
  std::shared_ptr<transport::InProcessBus> bus = transport::InProcessBus::create();
  std::unique_ptr<transport::InProcessEndpoint> ep = bus->connect("S1");
  std::unique_ptr<transport::InProcessEndpoint> base = bus->connect("base");
  // The base's swarm-time responder: the unit measures only once it can tell swarm time.
  timesync::TimeServer time_server{*base, world.clock(), 1};
  Collecting log;
  std::vector<transport::Measurement> got;
  std::unique_ptr<runtime::UnitRuntime> rt;

  explicit Rig(bool require_schedule = true, int k = 5, bool base_answers_time = true) {
    harness::HarnessOptions ho;
    harness::UnitPlan plan{"S1", {"L1"}, k, require_schedule};
    auto cfg = harness::unit_config_for(world, *world.unit("S1"), plan, ho);
    rt = std::make_unique<runtime::UnitRuntime>(
        cfg, runtime::UnitDevices{&dev.servo(), &dev.lidar(), &dev.camera()}, *ep, world.clock(),
        log.sink());
    if (base_answers_time) REQUIRE(time_server.start().ok());
    REQUIRE(base->subscribe(transport::MessageKind::measurement, "",
                            [this](const transport::Message& m) {
                              got.push_back(std::get<transport::Measurement>(m));
                            })
                .ok());
  }
  void run_for(hal::Duration d) {
    const auto until = world.clock().now() + d;
    while (world.clock().now() < until) {
      auto next = rt->step();
      REQUIRE(next.ok());
      base->poll(0ms);
      world.clock().advance_to(std::min(*next, until));
    }
  }
  void grant(double from_s, double to_s) {
    transport::Schedule s;
    s.header = {"S1", 1, 0, from_s};
    s.slots = {{"", from_s, to_s}};
    REQUIRE(base->publish(s).ok());
  }
  [[nodiscard]] double now_s() {
    return std::chrono::duration<double>(world.clock().now().time_since_epoch()).count();
  }
};

}  // namespace

TEST_CASE(
    "lifecycle: configure then activate then stop with each transition logged and no step before "
    "configure") {
  Rig rig;
  CHECK(rig.rt->state() == runtime::State::unconfigured);
  CHECK_FALSE(rig.rt->step().ok());
  CHECK_FALSE(rig.rt->activate().ok());  // not configured yet
  REQUIRE(rig.rt->configure().ok());
  CHECK(rig.rt->state() == runtime::State::inactive);
  CHECK_FALSE(rig.dev.servo_twin().torque_on());  // nothing commanded while inactive
  REQUIRE(rig.rt->activate().ok());
  CHECK(rig.rt->state() == runtime::State::active);
  CHECK(rig.dev.servo_twin().torque_on());
  rig.rt->stop();
  CHECK(rig.rt->state() == runtime::State::finished);
  CHECK_FALSE(rig.dev.servo_twin().torque_on());
  CHECK(rig.log.has("S1: unconfigured -> inactive"));
  CHECK(rig.log.has("S1: inactive -> active"));
  CHECK(rig.log.has("S1: active -> finished"));
}

TEST_CASE("the LiDAR never fires outside the base station's slots") {
  Rig rig;
  REQUIRE(rig.rt->configure().ok());
  REQUIRE(rig.rt->activate().ok());
  rig.run_for(4s);
  CHECK(rig.dev.acquisitions() == 0);
  CHECK(rig.rt->stats().lidar_not_scheduled > 0);
  CHECK(rig.got.empty());
  // A slot opens: readings and measurements follow, and stop again when it closes.
  const double t = rig.now_s();
  rig.grant(t, t + 3.0);
  rig.run_for(3s);
  const auto fired = rig.dev.acquisitions();
  CHECK(fired > 10);
  CHECK_FALSE(rig.got.empty());
  rig.run_for(2s);
  CHECK(rig.dev.acquisitions() <= fired + 1);
}

TEST_CASE(
    "measurements carry rho = f^-1(reading) + R and theta = encoder + pixel bearing at the image "
    "time") {
  Rig rig(false, 5);
  REQUIRE(rig.rt->configure().ok());
  REQUIRE(rig.rt->activate().ok());
  rig.run_for(20s);
  REQUIRE(rig.got.size() >= 5);
  const geometry::Pose2 p = *rig.world.unit_pose("S1");
  const Eigen::Vector2d l{3000, 600};
  const double true_rho = geometry::distance(p.position(), l);
  const double true_theta = geometry::wrap_angle(geometry::bearing(p.position(), l) - p.phi_rad);
  std::uint64_t seq = rig.got.front().header.seq;
  for (const auto& m : rig.got) {
    CHECK(m.header.unit == "S1");
    CHECK(m.target == "L1");
    CHECK(m.header.seq == seq++);  // consecutive per stream
    CHECK(m.rho == Approx(true_rho).margin(4 * m.sigma_rho + 20));
    CHECK(m.theta == Approx(true_theta).margin(0.012));
    CHECK(m.sigma_rho > 0);
    CHECK(m.sigma_theta > 0);
  }
  CHECK(rig.rt->stats().targets_completed >= 1);  // K = 5 readings, then the (only) target again
}

TEST_CASE(
    "a camera that goes away puts the unit in error and it recovers when the camera is back") {
  Rig rig(false);
  REQUIRE(rig.rt->configure().ok());
  REQUIRE(rig.rt->activate().ok());
  rig.run_for(1s);
  rig.dev.camera().disconnect();
  rig.run_for(1s);
  CHECK(rig.rt->state() == runtime::State::error);
  rig.run_for(2s);
  CHECK(rig.rt->state() == runtime::State::error);  // retries fail while unplugged
  rig.dev.camera().reconnect();
  rig.run_for(2s);
  CHECK(rig.rt->state() == runtime::State::active);
  CHECK(rig.rt->stats().recoveries == 1);
  CHECK(rig.log.has("active -> error: camera"));
  CHECK(rig.log.has("error -> active: recovered"));
}

TEST_CASE(
    "without swarm time the unit does not fire or publish, says it waits for the base, and "
    "measures once synced") {
  Rig rig(true, 5, /*base_answers_time=*/false);
  REQUIRE(rig.rt->configure().ok());
  REQUIRE(rig.rt->activate().ok());
  rig.grant(rig.now_s(), rig.now_s() + 60.0);  // a slot is open, but the unit cannot tell it is
  rig.run_for(3s);
  CHECK(rig.rt->sync_state() == timesync::SyncState::waiting);
  CHECK(rig.dev.acquisitions() == 0);
  CHECK(rig.rt->stats().lidar_unsynced > 0);
  CHECK(rig.got.empty());
  CHECK(rig.log.has("S1: waiting for time sync with base: no reply yet to"));
  REQUIRE(rig.time_server.start().ok());  // the base comes up
  rig.run_for(4s);
  CHECK(rig.rt->sync_state() == timesync::SyncState::synced);
  CHECK(rig.log.has("S1: time synced with base"));
  CHECK(rig.dev.acquisitions() > 0);
  REQUIRE_FALSE(rig.got.empty());
  // One clock in this rig: the swarm time published is the clock's own time, to the sync's error.
  CHECK(std::abs(rig.got.back().header.t - rig.now_s()) < 1.0);
}

TEST_CASE(
    "a unit without a required schedule still publishes nothing without swarm time: its readings "
    "are counted as unsynced") {
  Rig rig(false, 5, /*base_answers_time=*/false);
  REQUIRE(rig.rt->configure().ok());
  REQUIRE(rig.rt->activate().ok());
  rig.run_for(5s);
  CHECK(rig.dev.acquisitions() > 0);                 // it ranges ...
  CHECK(rig.rt->stats().measurements_unsynced > 0);  // ... but drops what it cannot stamp
  CHECK(rig.rt->stats().measurements == 0);
  CHECK(rig.got.empty());
}
