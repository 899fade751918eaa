// `swarmloc replay` through the base station's own loop: a simulator's log replayed with the
// plugin it ran with reproduces the run's scores exactly; another plugin runs on the very same
// measurements; a replay is deterministic.
#include <unistd.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>

#include "swarmloc/harness/harness.hpp"
#include "swarmloc/harness/replay.hpp"
#include "swarmloc/sim/scenario.hpp"

using namespace swarmloc;

namespace {

nlohmann::json metrics(const sim::Report& r) {
  return nlohmann::json::parse(r.metrics_json())["metrics"];
}

}  // namespace

TEST_CASE("replay: a simulator's log through its own plugin reproduces the run's scores") {
  auto s = sim::load_scenario(std::filesystem::path(SWARMLOC_SOURCE_DIR) / "scenarios/swarm.yaml");
  REQUIRE(s.ok());
  sim::Scenario sc = std::move(s).value();
  sc.swarm->count = 5;
  sc.swarm->known = 2;
  sc.swarm->x_max = 5000;
  sc.swarm->y_max = 5000;
  sc.experiment.duration_s = 10;
  const auto log = std::filesystem::temp_directory_path() /
                   ("swarmloc-replay-" + std::to_string(::getpid()) + ".jsonl");
  harness::RunOptions o;
  o.threads = 1;
  o.record = log;
  sim::Report report(sc.name);
  REQUIRE(harness::run_scenario(sc, o, report).ok());
  const auto ran = metrics(report);
  INFO(ran.dump());
  REQUIRE(ran.contains("position_rmse_mm"));

  auto r = harness::replay_log(log, {});
  REQUIRE(r.ok());
  const auto re = metrics(r->report);
  INFO(re.dump());
  CHECK(r->plugin == "tracker");
  CHECK(r->experiment == "swarm");
  CHECK(!r->truncated);
  for (const char* k : {"estimates", "position_rmse_mm", "estimated_fraction", "median_error_mm",
                        "within_1pct_fraction"})
    CHECK(re[k] == ran[k]);
  REQUIRE(r->report.estimates().size() == report.estimates().size());
  for (std::size_t i = 0; i < report.estimates().size(); ++i) {
    CHECK(r->report.estimates()[i].target == report.estimates()[i].target);
    CHECK(r->report.estimates()[i].estimate == report.estimates()[i].estimate);
    CHECK(r->report.estimates()[i].cov == report.estimates()[i].cov);
  }
  CHECK(r->received == re["replay"]["received"].get<std::uint64_t>());
  CHECK(r->solve_s.size() > 10);  // the base's 1 Hz solves and the scoring instants

  // Another estimator on the very same measurements, and the same answer every time.
  harness::ReplayOptions g;
  g.plugin = "gaussian";
  auto a = harness::replay_log(log, g);
  auto b = harness::replay_log(log, g);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  CHECK(a->plugin == "gaussian");
  CHECK(a->params_json == "{}");
  CHECK(a->received == r->received);
  CHECK(metrics(a->report)["position_rmse_mm"] == metrics(b->report)["position_rmse_mm"]);
  CHECK(metrics(a->report)["position_rmse_mm"] != re["position_rmse_mm"]);

  // A plugin that does not exist, or params it refuses, are errors, not a silent default.
  harness::ReplayOptions bad;
  bad.plugin = "no_such_plugin";
  CHECK(!harness::replay_log(log, bad).ok());
  bad.plugin = "tracker";
  bad.params_json = R"({"gate_typo": 3})";
  CHECK(!harness::replay_log(log, bad).ok());
  std::filesystem::remove(log);
}
