// Scenario smoke tests at reduced size: the shipped scenarios through the whole simulated stack
// (devices behind the HAL mocks, real drivers, detector, controller, runtime, in-process
// transport, base station with the gaussian plugin).
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>

#include "swarmloc/harness/harness.hpp"
#include "swarmloc/sim/scenario.hpp"

using namespace swarmloc;

namespace {

sim::Scenario scenario(const std::string& name) {
  auto s = sim::load_scenario(std::filesystem::path(SWARMLOC_SOURCE_DIR) / "scenarios" /
                              (name + ".yaml"));
  REQUIRE(s.ok());
  return std::move(s).value();
}

nlohmann::json metrics(const sim::Report& r) {
  return nlohmann::json::parse(r.metrics_json())["metrics"];
}

}  // namespace

TEST_CASE(
    "thesis-5.3 (one trial, 10 pairs): S2 is inter-calibrated against S1 to Table 5.4's order") {
  auto sc = scenario("thesis-5.3");
  harness::RunOptions o;
  o.subsample = 5;  // trial-1 only
  o.max_measurements = 10;
  o.threads = 1;
  sim::Report report(sc.name);
  auto s = harness::run_scenario(sc, o, report);
  REQUIRE(s.ok());
  const auto m = metrics(report);
  INFO(m.dump());
  REQUIRE(m["position_error_mm"].contains("trial-1"));
  CHECK(m["position_error_mm"]["trial-1"].get<double>() < 60.0);  // Table 5.4: tens of mm at 2.6 m
  CHECK(m["orientation_error_rad"]["trial-1"].get<double>() < 0.03);
  CHECK(s->measurements >= 20);
  CHECK(s->duplicates == 0);
}

TEST_CASE(
    "thesis-5.1 (4 positions from 0.75 to 8 m with 3 readings): individual and collaborative RMSE "
    "within thesis bounds") {
  auto sc = scenario("thesis-5.1");
  sc.experiment.ny = 1;  // one row: x0 + {0, 4, 8, 12} x 609.6 mm
  harness::RunOptions o;
  o.subsample = 4;  // trial-1 only
  o.max_measurements = 3;
  o.threads = 1;
  sim::Report report(sc.name);
  auto s = harness::run_scenario(sc, o, report);
  REQUIRE(s.ok());
  const auto m = metrics(report);
  INFO(m.dump());
  REQUIRE(m.contains("collaborative_rmse_pct"));
  CHECK(m["individual_rmse_pct"]["S1"].get<double>() < 1.5);
  CHECK(m["individual_rmse_pct"]["S2"].get<double>() < 1.5);
  CHECK(m["collaborative_rmse_pct"].get<double>() < 1.0);
}

// A reduced swarm: 5 units (2 known) in a 5 x 5 m area at the scenario's speed, 20 s, scored by
// the base every 5 s with the scenario's estimator (the tracker) and the base's target
// assignment. A regression guard (docs/runtime.md, "swarm"): measured best 66 mm, RMSE 165 mm,
// no reading on the wrong unit; before distinct two-colour looks and the assignment it was
// 1.9 m / 2.1 m.
TEST_CASE("swarm (5 units, 20 s): the base localizes moving units through its sliding window") {
  auto sc = scenario("swarm");
  sc.swarm->count = 5;
  sc.swarm->known = 2;
  sc.swarm->x_max = 5000;
  sc.swarm->y_max = 5000;
  sc.experiment.duration_s = 20;
  harness::RunOptions o;
  o.threads = 1;
  sim::Report report(sc.name);
  auto s = harness::run_scenario(sc, o, report);
  REQUIRE(s.ok());
  const auto m = metrics(report);
  INFO(m.dump());
  REQUIRE(m.contains("position_rmse_mm"));
  CHECK(m["estimates"].get<double>() >= 3);
  double best = 1e18;
  for (const auto& r : report.estimates())
    best = std::min(best, std::hypot(r.estimate.x() - r.truth.x(), r.estimate.y() - r.truth.y()));
  CHECK(best < 150.0);
  CHECK(m["position_rmse_mm"].get<double>() < 400.0);
  CHECK(m["plugin"] == "tracker");
  // Where the time went: searches, some of them at a pointing hint, and the visits' outcome.
  REQUIRE(m.contains("hinted_searches"));
  CHECK(m["searches"].get<double>() > 0);
  CHECK(m["hinted_searches"].get<double>() <= m["searches"].get<double>());
  CHECK(m["hint_first_stop_hits"].get<double>() <= m["hinted_searches"].get<double>());
  CHECK(m["visits_completed"].get<double>() + m["visits_timed_out"].get<double>() > 0);
  CHECK(m["estimated_fraction"].get<double>() > 0.0);
  CHECK(m["estimated_fraction"].get<double>() <= 1.0);
  // Identity: every reading is of the unit it names. Another unit stands at another bearing;
  // a beam that grazes the right cylinder's edge reads long (the background mixes in,
  // §5.1.2), but at the bearing of that cylinder, and such readings are rare.
  std::size_t long_reads = 0;
  for (const auto& r : report.measurements()) {
    INFO(r.from << " -> " << r.to << " at " << r.t << ": rho " << r.rho << " (true " << r.true_rho
                << "), theta " << r.theta << " (true " << r.true_theta << ")");
    CHECK(std::abs(geometry::wrap_angle(r.theta - r.true_theta)) < 0.05);
    CHECK(r.rho - r.true_rho > -300.0);
    if (std::abs(r.rho - r.true_rho) > 150.0) ++long_reads;
  }
  CHECK(static_cast<double>(long_reads) <=
        0.05 * static_cast<double>(report.measurements().size()));
  CHECK(s->duplicates == 0);
}

TEST_CASE(
    "fig-3.1 on separate machines, clocks 12 h apart and 20 ms round trips: synced within 2 ms and "
    "localized as on one clock") {
  auto sc = scenario("fig-3.1");
  sc.experiment.rounds =
      1;  // ~16 s simulated on a 640x360 camera: cheap enough for the sanitizer builds
  sc.camera.width = 640;
  sc.camera.height = 360;
  sim::DeploymentSpec far;
  far.clock_offset_s = 12 * 3600.0;
  far.clock_drift_ppm = 100;
  far.latency_ms = 10;
  far.jitter_ms = 5;
  far.loss = 0.01;
  auto run = [&](std::optional<sim::DeploymentSpec> d) {
    harness::RunOptions o;
    o.threads = 1;
    o.deployment = d;
    sim::Report report(sc.name);
    auto s = harness::run_scenario(sc, o, report);
    REQUIRE(s.ok());
    return metrics(report);
  };
  const auto apart = run(far);
  const auto one_clock = run(sim::DeploymentSpec::ideal());
  INFO("separate machines: " << apart.dump() << "\none clock: " << one_clock.dump());
  const auto& ts = apart["time_sync"];
  CHECK(ts["deployment"]["clock_offset_s"] == 43200.0);
  CHECK(ts["samples"].get<double>() > 20);  // every unit, once a simulated second
  // These seconds are the warm-up, while the 100 ppm drift is still being learnt (steady state
  // is under 1 ms at the 95th percentile: test_clock_sync, bench_timesync).
  CHECK(ts["error_median_ms"].get<double>() < 0.5);
  CHECK(ts["error_p95_ms"].get<double>() < 2.0);
  CHECK(ts["retransmitted"].get<double>() > 0);
  CHECK(one_clock["time_sync"]["error_max_ms"].get<double>() < 0.01);
  CHECK(apart["measurements"].get<double>() >= 0.8 * one_clock["measurements"].get<double>());
  for (const char* id : {"S2", "S3", "S5"}) {
    CHECK(apart["position_error_mm"][id].get<double>() < 40.0);
    CHECK(apart["position_error_mm"][id].get<double>() <
          one_clock["position_error_mm"][id].get<double>() + 25.0);
  }
}

namespace {
// Two units (one anchor) for 2 s of simulated time on a small camera: cheap enough to run on
// the wall clock.
sim::Scenario tiny_swarm(double duration_s) {
  auto s = sim::parse_scenario(
      "name: tiny\nworld:\n  camera: {width: 320, height: 180}\n"
      "swarm: {count: 2, known: 1, area: [0, 0, 3000, 3000], speed_mm_s: 100, waypoints: 3}\n"
      "experiment: {kind: swarm, duration_s: " +
          std::to_string(duration_s) + "}\n",
      "tiny.yaml");
  REQUIRE(s.ok());
  return std::move(s).value();
}

double run_wall_s(const sim::Scenario& sc, bool realtime, harness::RunSummary& summary) {
  harness::RunOptions o;
  o.threads = 1;
  o.realtime = realtime;
  sim::Report report(sc.name);
  const auto t0 = std::chrono::steady_clock::now();
  auto s = harness::run_scenario(sc, o, report);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  REQUIRE(s.ok());
  summary = *s;
  return wall;
}
}  // namespace

TEST_CASE(
    "realtime pacing: a paced run takes its simulated time on the wall clock, an unpaced one runs "
    "faster") {
  const auto sc = tiny_swarm(1.5);
  harness::RunSummary fast, paced;
  const double wall_fast = run_wall_s(sc, false, fast);
  const double wall_paced = run_wall_s(sc, true, paced);
  INFO("fast " << wall_fast << " s wall, paced " << wall_paced << " s wall for "
               << paced.simulated_s << " s simulated");
  REQUIRE(paced.simulated_s == Approx(1.5).margin(0.05));
  CHECK(wall_paced >= 0.95 * paced.simulated_s);  // never ahead of the wall clock
  CHECK(wall_paced <= paced.simulated_s + 1.0);   // and not far behind it (a loaded CI machine)
  CHECK(wall_fast < 0.6 * fast.simulated_s);
  CHECK(paced.frames > 0);
}

TEST_CASE(
    "the scenario estimator key chooses the base plugin, the command line overrides it, a bad one "
    "names file and key") {
  auto sc = tiny_swarm(0.5);
  sc.estimator = sim::EstimatorChoice{"tracker", R"({"accel_noise": 3000})"};
  harness::RunOptions o;
  CHECK(harness::resolve_estimator(sc, o).plugin == "tracker");
  CHECK(harness::resolve_estimator(sc, o).params_json == R"({"accel_noise": 3000})");
  o.plugin = "gaussian";  // another plugin: the scenario's params are not for it
  CHECK(harness::resolve_estimator(sc, o).plugin == "gaussian");
  CHECK(harness::resolve_estimator(sc, o).params_json == "{}");
  o.plugin_params = R"({"refine_within_wave": true})";
  CHECK(harness::resolve_estimator(sc, o).params_json == R"({"refine_within_wave": true})");
  sim::Scenario plain = sc;
  plain.estimator.reset();
  CHECK(harness::resolve_estimator(plain, harness::RunOptions{}).plugin == "gaussian");

  harness::RunOptions run;
  run.threads = 1;
  sim::Report report(sc.name);
  REQUIRE(harness::run_scenario(sc, run, report).ok());
  CHECK(nlohmann::json::parse(report.metrics_json())["metrics"]["plugin"] == "tracker");
  sc.estimator = sim::EstimatorChoice{"tracker", R"({"no_such_param": 1})"};
  sim::Report bad(sc.name);
  auto r = harness::run_scenario(sc, run, bad);
  REQUIRE_FALSE(r.ok());
  CHECK_THAT(r.error().message, Catch::Contains("tiny.yaml: estimator:"));
  CHECK_THAT(r.error().message, Catch::Contains("no_such_param"));
}
