// Scenario smoke tests at reduced size: the shipped scenarios through the whole simulated stack
// (devices behind the HAL mocks, real drivers, detector, controller, runtime, in-process
// transport, base station with the gaussian plugin).
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "swarmloc/harness/harness.hpp"
#include "swarmloc/sim/scenario.hpp"

using namespace swarmloc;

namespace {

sim::Scenario scenario(const std::string& name) {
  auto s = sim::load_scenario(std::filesystem::path(SWARMLOC_SOURCE_DIR) / "scenarios" / (name + ".yaml"));
  REQUIRE(s.ok());
  return std::move(s).value();
}

nlohmann::json metrics(const sim::Report& r) { return nlohmann::json::parse(r.metrics_json())["metrics"]; }

}  // namespace

TEST_CASE("thesis-5.3 (one trial, 10 pairs): S2 is inter-calibrated against S1 to Table 5.4's order") {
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
  CHECK(m["position_error_mm"]["trial-1"].get<double>() < 60.0);   // Table 5.4: tens of mm at 2.6 m
  CHECK(m["orientation_error_rad"]["trial-1"].get<double>() < 0.03);
  CHECK(s->measurements >= 20);
  CHECK(s->duplicates == 0);
}

TEST_CASE("thesis-5.1 (4 positions from 0.75 to 8 m with 3 readings): individual and collaborative RMSE within thesis bounds") {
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
// the base every 5 s through its sliding window (kSwarmWindowS). A regression guard: today the best
// estimate is 0.3 m off and the RMSE 1.6 m (see docs/runtime.md, "swarm").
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
  for (const auto& r : report.estimates()) best = std::min(best, std::hypot(r.estimate.x - r.truth.x, r.estimate.y - r.truth.y));
  CHECK(best < 600.0);  // 307 mm measured with the gaussian plugin
  CHECK(m["position_rmse_mm"].get<double>() < 3000.0);  // 1645 mm measured
  CHECK(s->duplicates == 0);
}
