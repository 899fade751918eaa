// Where the unit's and the base's epochs come from: the wall clock for the processes, a
// counted source in the simulator, so that a seeded simulation is the same run every time.
#include <catch2/catch.hpp>

#include "support/sim_world.hpp"
#include "swarmloc/harness/harness.hpp"
#include "swarmloc/harness/sim_devices.hpp"
#include "swarmloc/runtime/unit_runtime.hpp"
#include "swarmloc/sim/world.hpp"
#include "swarmloc/transport/epoch.hpp"
#include "swarmloc/transport/in_process.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;

namespace {

sim::World one_unit_world() {
  sim::CameraModel cam;
  cam.width = 480;
  cam.height = 270;
  sim::World w(sim::Room{}, cam);
  sim::UnitSpec u;
  u.id = "S1";
  u.pose = {0, 0, 0.05};
  u.noise = *sim::noise_preset("thesis-S2");
  u.known = true;
  u.look.top = *sim::colour_by_name("cyan");
  u.look.bottom = *sim::colour_by_name("magenta");
  REQUIRE(w.add_unit(u).ok());
  test::add_landmark(w, "L1", {2500, 300}, "red", "blue");
  return w;
}

// Epochs of one seeded simulation with a process restart: the base's, the unit's first and
// its second run's, and what the fault report says of them.
struct RunEpochs {
  std::uint64_t base = 0, first = 0, second = 0;
  std::string mechanism;
};

RunEpochs seeded_run_with_restart() {
  sim::World world = one_unit_world();
  harness::HarnessOptions o;
  o.seed = 3;
  sim::FaultSpec f;
  f.at_s = 3.0;
  f.unit = "S1";
  f.type = sim::FaultType::process_restart;
  f.origin = "test";
  o.faults = {f};
  auto made = harness::Harness::create(world, {{"S1", {"L1"}, 1000, true}}, o);
  if (!made) FAIL(made.error().message);
  auto h = std::move(made).value();
  REQUIRE(h->start().ok());
  RunEpochs e;
  e.base = h->base().epoch();
  e.first = h->runtime("S1").epoch();
  REQUIRE(h->run_until([&] { return !h->fault_records().front().mechanism.empty(); }, 8s).ok());
  e.second = h->runtime("S1").epoch();
  REQUIRE(h->fault_records().size() == 1);
  e.mechanism = h->fault_records().front().mechanism;
  return e;
}

}  // namespace

TEST_CASE("epoch: the wall-clock source follows the clock and never hands out an epoch twice") {
  std::uint64_t now_us = 1000;
  auto epochs = transport::wall_clock_epochs([&] { return now_us; });
  CHECK(epochs() == 1000);
  CHECK(epochs() == 1001);  // the same microsecond: still a new epoch
  auto copy = epochs;       // copies share the count (a unit's every run)
  CHECK(copy() == 1002);
  now_us = 5000;
  CHECK(epochs() == 5000);
  now_us = 10;  // the clock stepped back
  CHECK(copy() == 5001);
}

TEST_CASE("epoch: the default source is the wall clock in microseconds") {
  const std::uint64_t before = transport::wall_clock_us();
  const std::uint64_t e = transport::wall_clock_epochs()();
  CHECK(e >= before);
  CHECK(e <= transport::wall_clock_us());
}

TEST_CASE("epoch: the counted source counts from its first, its copies with it") {
  auto epochs = transport::counted_epochs(7);
  auto copy = epochs;
  CHECK(epochs() == 7);
  CHECK(copy() == 8);
  CHECK(epochs() == 9);
}

TEST_CASE(
    "epoch: the runtime takes its epoch from the injected source at configure and publishes under "
    "it") {
  sim::World world = one_unit_world();
  harness::SimUnitDevices dev{world, *world.unit("S1"), 10.0, 5};
  auto bus = transport::InProcessBus::create();
  auto ep = bus->connect("S1");
  harness::HarnessOptions ho;
  auto cfg = harness::unit_config_for(world, *world.unit("S1"), {"S1", {"L1"}, 5, false}, ho);
  int calls = 0;
  runtime::UnitRuntime rt(cfg, runtime::UnitDevices{&dev.servo(), &dev.lidar(), &dev.camera()}, *ep,
                          world.clock(), runtime::null_sink(), [&] {
                            ++calls;
                            return std::uint64_t{424242};
                          });
  CHECK(calls == 0);
  REQUIRE(rt.configure().ok());
  CHECK(calls == 1);
  CHECK(rt.epoch() == 424242);
}

TEST_CASE(
    "epoch: a seeded simulation with a unit restart gives the same epochs every run, the restart a "
    "newer one") {
  const RunEpochs a = seeded_run_with_restart();
  const RunEpochs b = seeded_run_with_restart();
  CHECK(a.second > a.first);
  CHECK(a.base == b.base);
  CHECK(a.first == b.first);
  CHECK(a.second == b.second);
  CHECK(a.mechanism == b.mechanism);
  CHECK_THAT(a.mechanism, Catch::Contains("base saw 1 restart(s)"));
}
