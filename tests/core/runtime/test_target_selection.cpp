// Target selection: the base's assignment reaches the unit as schedule slots that name targets;
// the unit cycles through exactly those of its configured targets.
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

sim::World two_landmarks() {
  sim::World w;
  sim::UnitSpec u;
  u.id = "S1";
  u.pose = {0, 0, 0.0};
  u.noise = *sim::noise_preset("thesis-S2");
  u.known = true;
  u.look.top = *sim::colour_by_name("cyan");
  u.look.bottom = *sim::colour_by_name("magenta");
  REQUIRE(w.add_unit(u).ok());
  test::add_landmark(w, "L1", {3000, 300}, "red", "blue");
  test::add_landmark(w, "L2", {2500, -900}, "green", "yellow");
  test::add_landmark(w, "L3", {-2500, -1500}, "orange",
                     "purple");  // behind the unit, to its right: the blind sweep's long way round
  return w;
}

struct Rig {
  sim::World world = two_landmarks();
  harness::SimUnitDevices dev{world, *world.unit("S1"), 10.0, 11};
  std::shared_ptr<transport::InProcessBus> bus = transport::InProcessBus::create();
  std::unique_ptr<transport::InProcessEndpoint> ep = bus->connect("S1");
  std::unique_ptr<transport::InProcessEndpoint> base = bus->connect("base");
  // The base's swarm-time responder: the unit measures only once it can tell swarm time.
  timesync::TimeServer time_server{*base, world.clock(), 1};
  std::vector<transport::Measurement> got;
  std::unique_ptr<runtime::UnitRuntime> rt;
  std::uint64_t seq = 0;

  explicit Rig(std::vector<std::string> targets = {"L1", "L2"}) {
    harness::HarnessOptions ho;
    harness::UnitPlan plan{"S1", std::move(targets), 3, true};
    auto cfg = harness::unit_config_for(world, *world.unit("S1"), plan, ho);
    rt = std::make_unique<runtime::UnitRuntime>(
        cfg, runtime::UnitDevices{&dev.servo(), &dev.lidar(), &dev.camera()}, *ep, world.clock(),
        runtime::null_sink());
    REQUIRE(time_server.start().ok());
    REQUIRE(base->subscribe(transport::MessageKind::measurement, "",
                            [this](const transport::Message& m) {
                              got.push_back(std::get<transport::Measurement>(m));
                            })
                .ok());
    REQUIRE(rt->configure().ok());
    REQUIRE(rt->activate().ok());
  }
  [[nodiscard]] double now_s() {
    return std::chrono::duration<double>(world.clock().now().time_since_epoch()).count();
  }
  // The base's schedule: one open window, one slot per named target ("" = any target).
  void schedule(const std::vector<std::string>& targets, double length_s = 60) {
    transport::Schedule s;
    s.header = {"S1", 1, seq++, now_s()};
    for (const auto& t : targets) s.slots.push_back({t, now_s(), now_s() + length_s});
    REQUIRE(base->publish(s).ok());
  }
  void schedule_slots(std::vector<transport::ScheduleSlot> slots) {
    transport::Schedule s;
    s.header = {"S1", 1, seq++, now_s()};
    s.slots = std::move(slots);
    REQUIRE(base->publish(s).ok());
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
};

}  // namespace

TEST_CASE("target selection: slots naming no target leave the unit cycling through all it knows") {
  Rig rig;
  rig.schedule({""});
  rig.run_for(100ms);
  CHECK(rig.rt->active_targets() == std::vector<std::string>{"L1", "L2"});
  CHECK(rig.rt->stats().retargets == 0);
}

TEST_CASE(
    "target selection: the targets the schedule names become the unit's cycle, and only they are "
    "measured") {
  Rig rig;
  rig.schedule({"L2"});
  rig.run_for(100ms);
  CHECK(rig.rt->active_targets() == std::vector<std::string>{"L2"});
  CHECK(rig.rt->current_target() == "L2");
  CHECK(rig.rt->stats().retargets == 1);
  rig.run_for(15s);
  REQUIRE(rig.got.size() >= 3);
  for (const auto& m : rig.got) CHECK(m.target == "L2");
  // The base moves it on to L1: what it measures from then on is L1.
  rig.schedule({"L1"});
  rig.run_for(100ms);
  const std::size_t before = rig.got.size();
  CHECK(rig.rt->current_target() == "L1");
  rig.run_for(15s);
  REQUIRE(rig.got.size() >= before + 3);
  for (std::size_t i = before; i < rig.got.size(); ++i) CHECK(rig.got[i].target == "L1");
}

TEST_CASE("target selection: a visit in progress goes on when its target stays named") {
  Rig rig;
  rig.schedule({"L1"});
  rig.run_for(100ms);
  REQUIRE(rig.rt->current_target() == "L1");
  rig.schedule({"L2", "L1"});
  rig.run_for(100ms);
  CHECK(rig.rt->active_targets() == std::vector<std::string>{"L2", "L1"});
  CHECK(rig.rt->current_target() == "L1");
}

TEST_CASE("target selection: a named target the unit has no colours for is counted and ignored") {
  Rig rig;
  rig.schedule({"L9", "L2"});
  rig.run_for(100ms);
  CHECK(rig.rt->active_targets() == std::vector<std::string>{"L2"});
  CHECK(rig.rt->stats().unknown_assigned == 1);
  rig.schedule({"L9"});  // nothing it knows: back to its own cycle
  rig.run_for(100ms);
  CHECK(rig.rt->active_targets() == std::vector<std::string>{"L1", "L2"});
  CHECK(rig.rt->stats().unknown_assigned == 2);
}

TEST_CASE(
    "target selection: a slot's pointing hint starts the search at the target, sooner than a blind "
    "sweep") {
  // L3 stands at (-2500, -1500) of S1 (at the origin, facing +x): bearing -2.60 rad. The
  // base's hint is a little off (0.08 rad), as an estimate would be.
  const double bearing = std::atan2(-1500.0, -2500.0) + 0.08;
  auto first_measurement_s = [&](bool hinted, runtime::RuntimeStats& stats) {
    Rig rig({"L1", "L2", "L3"});
    std::optional<transport::PointingHint> hint;
    if (hinted) hint = transport::PointingHint{bearing, 0.05};
    const double t0 = rig.now_s();
    rig.schedule_slots({{"L3", t0, t0 + 60, hint}});
    while (rig.got.empty() && rig.now_s() - t0 < 30) rig.run_for(100ms);
    stats = rig.rt->stats();
    REQUIRE_FALSE(rig.got.empty());
    CHECK(rig.got.front().target == "L3");
    return rig.got.front().header.t - t0;
  };
  runtime::RuntimeStats with_hint, blind;
  const double t_hint = first_measurement_s(true, with_hint);
  const double t_blind = first_measurement_s(false, blind);
  CAPTURE(t_hint, t_blind);
  CHECK(t_hint + 2.0 < t_blind);  // the blind sweep needs four stops (≈ 1 s each) to get there
  CHECK(with_hint.hinted_searches == 1);
  CHECK(with_hint.hint_first_stop_hits == 1);
  CHECK(with_hint.hint_fallbacks == 0);
  CHECK(blind.hinted_searches == 0);
  CHECK(blind.searches >= 1);
}

TEST_CASE(
    "target selection: a hint that arrives while the visit searches blind restarts the search "
    "there") {
  const double bearing = std::atan2(-1500.0, -2500.0);
  Rig rig({"L1", "L2", "L3"});
  const double t0 = rig.now_s();
  rig.schedule_slots({{"L3", t0, t0 + 60}});
  rig.run_for(500ms);
  REQUIRE(rig.rt->current_target() == "L3");
  REQUIRE(rig.rt->phase() == runtime::TargetPhase::search);
  rig.schedule_slots({{"L3", t0, t0 + 60, transport::PointingHint{bearing, 0.05}}});
  rig.run_for(100ms);
  CHECK(rig.rt->stats().hinted_searches == 1);
  while (rig.got.empty() && rig.now_s() - t0 < 20) rig.run_for(100ms);
  CHECK(rig.rt->stats().hint_first_stop_hits == 1);
  // Once per visit: a later schedule with the same hint does not restart a search again.
  rig.schedule_slots({{"L3", t0, t0 + 60, transport::PointingHint{bearing, 0.05}}});
  rig.run_for(100ms);
  CHECK(rig.rt->stats().hinted_searches == 1);
}

TEST_CASE(
    "target selection: the same targets re-ranked by the base change nothing, the cycle keeps its "
    "order") {
  Rig rig({"L1", "L2", "L3"});
  rig.schedule({"L1", "L2"});
  rig.run_for(100ms);
  REQUIRE(rig.rt->current_target() == "L1");
  const auto retargets = rig.rt->stats().retargets;
  rig.schedule({"L2", "L1"});
  rig.run_for(100ms);
  CHECK(rig.rt->stats().retargets == retargets);
  CHECK(rig.rt->active_targets() == std::vector<std::string>{"L1", "L2"});
  CHECK(rig.rt->current_target() == "L1");
}
