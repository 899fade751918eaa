// Many simulated units in one process: each keeps its own time line (Harness::Unit::clock), so
// one unit's blocking device I/O does not take the others' time.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <string>

#include "support/sim_world.hpp"
#include "swarmloc/harness/harness.hpp"
#include "swarmloc/sim/world.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;

TEST_CASE(
    "harness: eight units each sample their encoder at 100 Hz and see 10 frames a second, as one "
    "unit alone does") {
  sim::CameraModel cam;
  cam.width = 320;
  cam.height = 180;
  sim::World world(sim::Room{}, cam);
  std::vector<harness::UnitPlan> plans;
  for (int i = 0; i < 8; ++i) {
    sim::UnitSpec u;
    u.id = "S" + std::to_string(i + 1);
    u.pose = {0, 600.0 * i, std::atan2(2100.0 - 600.0 * i, 3000.0)};  // each faces the landmark
    u.noise = *sim::noise_preset("thesis-S2");
    u.known = true;
    u.look.top = *sim::colour_by_name("cyan");
    u.look.bottom = *sim::colour_by_name("magenta");
    REQUIRE(world.add_unit(u).ok());
    plans.push_back({u.id, {"L1"}, 1000, true});
  }
  test::add_landmark(world, "L1", {3000, 2100}, "red", "blue");
  auto made = harness::Harness::create(world, plans, {});
  REQUIRE(made.ok());
  auto& h = **made;
  REQUIRE(h.start().ok());
  const double t0 = world.time_s();
  REQUIRE(h.run_until([] { return false; }, 3s).ok());
  const double run_s = world.time_s() - t0;
  REQUIRE(run_s == Approx(3.0).margin(0.01));
  for (const auto& p : plans) {
    const auto& s = h.runtime(p.id).stats();
    INFO(p.id << ": " << s.encoder_samples << " encoder samples, " << s.frames << " frames in "
              << run_s << " s");
    // With one clock shared by all, every unit's bus transactions and LiDAR acquisitions took
    // everyone's time: these eight sampled their encoders at 85-90 Hz, twenty units at 29 Hz.
    CHECK(static_cast<double>(s.encoder_samples) >= 0.95 * 100.0 * run_s);
    CHECK(static_cast<double>(s.frames) >= 0.95 * 10.0 * run_s);
    CHECK(s.measurements > 0);
  }
}
