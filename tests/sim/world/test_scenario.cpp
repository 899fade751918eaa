#include <catch2/catch.hpp>

#include <filesystem>
#include <set>

#include "swarmloc/sim/scenario.hpp"

using namespace swarmloc::sim;
using swarmloc::geometry::bearing;
using swarmloc::geometry::distance;
using swarmloc::geometry::Pose2;
using swarmloc::geometry::wrap_angle;

namespace {
const std::filesystem::path kDir = std::filesystem::path(SWARMLOC_SOURCE_DIR) / "scenarios";

std::string error_of(const std::string& yaml) {
  auto s = parse_scenario(yaml, "bad.yaml");
  REQUIRE_FALSE(s.ok());
  return s.error().message;
}
}  // namespace

TEST_CASE("scenario: every shipped scenario loads and builds its world") {
  for (const char* name :
       {"thesis-5.1", "thesis-5.2", "thesis-5.3", "fig-3.1", "swarm", "swarm-100"}) {
    INFO(name);
    auto s = find_scenario(name, {kDir});
    if (!s) FAIL(s.error().message);
    CHECK(s->name == name);
    const std::size_t trials = std::max<std::size_t>(1, s->trials.size());
    for (std::size_t t = 0; t < trials; ++t) REQUIRE(s->build_world(t).ok());
  }
}

TEST_CASE("scenario: thesis-5.1 carries the Table 5.1 poses and a 90-position grid") {
  auto s = find_scenario("thesis-5.1", {kDir});
  REQUIRE(s.ok());
  REQUIRE(s->trials.size() == 4);
  CHECK(s->trials[3].poses.at("S2").y_mm == Approx(2334.9));
  CHECK(s->trials[0].approx_poses.at("S2").y_mm == Approx(509.6));
  CHECK(s->experiment.kind == ExperimentKind::stationary_grid);
  CHECK(s->experiment.nx * s->experiment.ny == 90);
  auto w = s->build_world(1);
  REQUIRE(w.ok());
  CHECK(w->unit_pose("S1")->phi_rad == Approx(-0.0100));
  CHECK(w->unit("S1")->noise.servo_zero_step == 2037);
}

TEST_CASE("scenario: thesis-5.3 reproduces the Table 5.3 ground-truth distances") {
  auto s = find_scenario("thesis-5.3", {kDir});
  REQUIRE(s.ok());
  // Trial 3 uses S1 y = 1359.0 (Table 5.2 prints 1539.0, a transposition: 1359.0 gives
  // Table 5.3's distance and theta_21). Table 5.3's angles agree with the poses to ~1.5 mrad,
  // except trial 3's theta_12 (-0.4323 printed, the poses give -0.4023 either way).
  const double expected[] = {2561.5, 3738.6, 4663.9, 6674.7, 9716.7};
  const double theta12[] = {-2.3584, -0.8659, -0.4323, -0.8472, -1.0129};
  const double theta21[] = {-0.3717, 0.0410, 1.3387, 1.1867, 1.3635};
  for (std::size_t t = 0; t < 5; ++t) {
    auto w = s->build_world(t);
    REQUIRE(w.ok());
    const Pose2 s1 = *w->unit_pose("S1"), s2 = *w->unit_pose("S2");
    CHECK(distance(s1.position(), s2.position()) == Approx(expected[t]).margin(0.2));
    if (t != 2)
      CHECK(wrap_angle(bearing(s1.position(), s2.position()) - s1.phi_rad) ==
            Approx(theta12[t]).margin(2e-3));
    CHECK(wrap_angle(bearing(s2.position(), s1.position()) - s2.phi_rad) ==
          Approx(theta21[t]).margin(2e-3));
  }
}

TEST_CASE("scenario: thesis-5.2 puts the landmark on the zig-zag robot and honours the speed") {
  auto s = find_scenario("thesis-5.2", {kDir});
  REQUIRE(s.ok());
  auto slow = s->build_world(0, 100.0), fast = s->build_world(0, 150.0);
  REQUIRE(slow.ok());
  REQUIRE(fast.ok());
  slow->advance(std::chrono::seconds{20});
  fast->advance(std::chrono::seconds{20});
  const Eigen::Vector2d start{914.4, -609.6 - 220.8};
  CHECK(distance(*slow->landmark_position("L1"), start) <
        distance(*fast->landmark_position("L1"), start));
}

TEST_CASE("scenario: the swarm block generates units, the first ones known and static") {
  auto s = find_scenario("swarm", {kDir});
  REQUIRE(s.ok());
  auto w = s->build_world();
  REQUIRE(w.ok());
  REQUIRE(w->units().size() == 20);
  CHECK(w->units()[0].known);
  CHECK_FALSE(w->units()[4].known);
  CHECK(w->units()[4].carrier.has_value());
  // Every look is its own ordered pair of two different colours: no detector can take one
  // unit's lower half (or a landmark with the same sections) for another unit.
  std::set<std::pair<int, int>> looks;
  for (const auto& u : w->units()) {
    INFO(u.id);
    CHECK(u.look.top.h != u.look.bottom.h);
    CHECK(looks.insert({u.look.top.h, u.look.bottom.h}).second);
  }
}

TEST_CASE("scenario: errors name the file, the line and the key") {
  CHECK_THAT(error_of("name: x\nunits:\n  - {id: S1, pose: [1, 2]}\n"),
             Catch::Contains("bad.yaml:3: units[0].pose: expected [x, y, phi]"));
  CHECK_THAT(error_of("name: x\nunitz: []\n"), Catch::Contains("bad.yaml:2: unitz: unknown key"));
  CHECK_THAT(error_of("name: x\nunits:\n  - {id: S1, noise: thesis-S7}\n"),
             Catch::Contains("units[0].noise: noise preset 'thesis-S7' unknown"));
  CHECK_THAT(error_of("name: x\nunits:\n  - {id: S1}\n  - {id: S1}\n"),
             Catch::Contains("units[1].id: id 'S1' used twice"));
  CHECK_THAT(error_of("name: x\nunits:\n  - {id: S1, colours: [red, mauve]}\n"),
             Catch::Contains("units[0].colours[1]: colour 'mauve' unknown"));
  CHECK_THAT(error_of("name: x\nexperiment: {kind: tracking}\n"),
             Catch::Contains("experiment: kind tracking needs robot"));
  CHECK_THAT(error_of("name: x\nexperiment: {kind: inter_calibration, known: S1, unknown: S2, "
                      "measurement_counts: [1]}\n"),
             Catch::Contains("experiment.known: 'S1' is no unit or landmark"));
  CHECK_THAT(error_of("name: x\nworld: {tile_mm: 300}\n"), Catch::Contains("world.tile_mm"));
  CHECK_THAT(error_of("name: x\nworld:\n  camera: {hfov_deg: 200}\n"),
             Catch::Contains("bad.yaml:3: world.camera.hfov_deg: must be in (1, 179), got 200"));
  CHECK_THAT(
      error_of("name: x\nunits:\n  - {id: S1, camera_latency_ms: 900}\n"),
      Catch::Contains("bad.yaml:3: units[0].camera_latency_ms: must be in [0, 500], got 900"));
  CHECK_THAT(error_of("name: x\ndeployment:\n  loss: 0.9\n"),
             Catch::Contains("bad.yaml:3: deployment.loss: must be in [0, 0.5]"));
  CHECK_THAT(
      error_of("name: x\nworld:\n  room: {x_min: 0, y_min: 0, x_max: 1, y_max: 1, wal: red}\n"),
      Catch::Contains("bad.yaml:3: world.room.wal: unknown key"));
  CHECK_THAT(error_of("name: x\nunits: [\n"), Catch::Contains("bad.yaml"));
  CHECK_THAT(error_of("name: x\nunits:\n  - {id: S1, pose: [0, 0, zero]}\n"),
             Catch::Contains("units[0].pose[2]: expected a number"));
  auto missing = find_scenario("no-such", {kDir});
  REQUIRE_FALSE(missing.ok());
  CHECK_THAT(missing.error().message, Catch::Contains("no-such.yaml"));
}

TEST_CASE("scenario: the estimator key selects the base's plugin and its params as JSON") {
  auto s = parse_scenario(
      "name: x\nestimator:\n  plugin: tracker\n  params: {accel_noise: 4000, reinit_after: 3}\n",
      "e.yaml");
  REQUIRE(s.ok());
  REQUIRE(s->estimator.has_value());
  CHECK(s->estimator->plugin == "tracker");
  CHECK(s->estimator->params_json == R"({"accel_noise":4000,"reinit_after":3})");
  auto none = parse_scenario("name: x\n", "e.yaml");
  REQUIRE(none.ok());
  CHECK_FALSE(none->estimator.has_value());
  auto bare = parse_scenario("name: x\nestimator: {plugin: joint}\n", "e.yaml");
  REQUIRE(bare.ok());
  CHECK(bare->estimator->params_json == "{}");
}

TEST_CASE("scenario: a bad estimator key names the file, the line and the key") {
  CHECK_THAT(error_of("name: x\nestimator: {params: {}}\n"),
             Catch::Contains("bad.yaml: estimator.plugin: missing"));
  CHECK_THAT(error_of("name: x\nestimator: {plugin: tracker, gate: 3}\n"),
             Catch::Contains("bad.yaml:2: estimator.gate: unknown key"));
  CHECK_THAT(error_of("name: x\nestimator: {plugin: [a, b]}\n"),
             Catch::Contains("estimator.plugin: expected a string"));
  CHECK_THAT(error_of("name: x\nestimator: {plugin: ../evil}\n"),
             Catch::Contains("estimator.plugin: '../evil' is not an id"));
  CHECK_THAT(error_of("name: x\nestimator: {plugin: tracker, params: [1, 2]}\n"),
             Catch::Contains("estimator.params: expected a map of plugin parameters"));
  CHECK_THAT(error_of("name: x\nestimator: tracker\n"),
             Catch::Contains("bad.yaml:2: estimator: expected a map"));
}

TEST_CASE("scenario: swarm.yaml selects the tracker, the estimator for moving units") {
  auto s = find_scenario("swarm", {kDir});
  REQUIRE(s.ok());
  REQUIRE(s->estimator.has_value());
  CHECK(s->estimator->plugin == "tracker");
}

TEST_CASE("scenario: swarm-100 is a hundred units at the swarm's density, 16 anchors, U001-U100") {
  auto s = find_scenario("swarm-100", {kDir});
  REQUIRE(s.ok());
  auto w = s->build_world();
  REQUIRE(w.ok());
  REQUIRE(w->units().size() == 100);
  int known = 0;
  for (const auto& u : w->units()) known += u.known ? 1 : 0;
  CHECK(known == 16);
  CHECK(w->units().front().id == "U001");
  CHECK(w->units().back().id == "U100");
  CHECK(s->experiment.max_range_mm == 8000);
}
