// Worker threads (RunOptions::threads) run a scenario's trials, or one run's frame rows and
// detector particles. Either way the report must be that of one thread, and the caller's
// progress and log callbacks are called only from the workers the runner started. Its own
// executable so that the TSan job (which runs only the tests that start threads) builds this
// and not the rest of the harness tests.
#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "swarmloc/harness/harness.hpp"
#include "swarmloc/sim/scenario.hpp"

using namespace swarmloc;

namespace {

struct Run {
  nlohmann::json metrics;
  harness::RunSummary summary;
  std::set<std::thread::id> progress_threads;
  std::size_t log_lines = 0;
};

Run run_thesis_5_1(int threads) {
  auto loaded = sim::load_scenario(std::filesystem::path(SWARMLOC_SOURCE_DIR) / "scenarios" /
                                   "thesis-5.1.yaml");
  REQUIRE(loaded.ok());
  auto sc = std::move(loaded).value();
  // Small enough for the TSan job: one row of three positions (two kept by the subsample), a
  // quarter-size image (the detector and controller work in pixels of whatever size).
  sc.experiment.nx = 3;
  sc.experiment.ny = 1;
  sc.camera.width /= 2;
  sc.camera.height /= 2;
  Run run;
  std::mutex m;
  harness::RunOptions o;
  o.subsample = 2;  // trial-1 and trial-3: two trials, so two workers have one each
  o.max_measurements = 2;
  o.threads = threads;
  o.progress = [&](double, const std::string&) {
    std::lock_guard lock(m);
    run.progress_threads.insert(std::this_thread::get_id());
  };
  o.log = [&](runtime::LogLevel, std::string_view, std::string_view) {
    std::lock_guard lock(m);
    ++run.log_lines;
  };
  sim::Report report(sc.name);
  auto s = harness::run_scenario(sc, o, report);
  REQUIRE(s.ok());
  run.summary = *s;
  run.metrics = nlohmann::json::parse(report.metrics_json())["metrics"];
  return run;
}

}  // namespace

TEST_CASE("thesis-5.1 on two worker threads gives the report of one thread, trial by trial") {
  const auto one = run_thesis_5_1(1);
  const auto two = run_thesis_5_1(2);
  INFO("1 thread: " << one.metrics.dump() << "\n2 threads: " << two.metrics.dump());
  REQUIRE(one.metrics.contains("collaborative_rmse_pct"));
  CHECK(one.metrics == two.metrics);
  CHECK(one.summary.measurements == two.summary.measurements);
  CHECK(one.summary.measurements > 0);
  CHECK(one.summary.frames == two.summary.frames);
  CHECK(one.summary.duplicates == 0);
  CHECK(two.summary.duplicates == 0);
  // One thread reports progress from the caller's thread only; two from the caller's and a
  // worker's (both trials call progress at least once).
  CHECK(one.progress_threads.size() == 1);
  CHECK(two.progress_threads.size() == 2);
  CHECK(one.log_lines == two.log_lines);
}

namespace {

struct SwarmRun {
  nlohmann::json metrics;
  std::vector<std::string> estimates, measurements;  // every field, as text
  harness::RunSummary summary;
};

// tests/data/swarm-small (six moving units, the tracker), cut to a few seconds of a quarter-size
// camera so the TSan job can run it.
SwarmRun run_swarm_small(int threads) {
  auto loaded = sim::load_scenario(std::filesystem::path(SWARMLOC_SOURCE_DIR) /
                                   "tests/data/swarm-small.yaml");
  REQUIRE(loaded.ok());
  auto sc = std::move(loaded).value();
  sc.experiment.duration_s = 15;
  sc.camera.width /= 2;
  sc.camera.height /= 2;
  harness::RunOptions o;
  o.threads = threads;
  sim::Report report(sc.name);
  auto s = harness::run_scenario(sc, o, report);
  if (!s) FAIL(s.error().message);
  SwarmRun run;
  run.summary = *s;
  run.metrics = nlohmann::json::parse(report.metrics_json())["metrics"];
  for (const auto& e : report.estimates())
    run.estimates.push_back(
        fmt::format("{} {} {} {} {} {} {} {} {} {} {} {} {} {}", e.trial, e.group, e.estimator,
                    e.target, e.t, e.truth.x(), e.truth.y(), e.estimate.x(), e.estimate.y(),
                    e.estimate_phi.value_or(-99), e.cov[0], e.cov[1], e.cov[3], e.range_mm));
  for (const auto& m : report.measurements())
    run.measurements.push_back(fmt::format("{} {} {} {} {} {} {} {}", m.from, m.to, m.t, m.rho,
                                           m.theta, m.sigma_rho, m.sigma_theta, m.true_rho));
  return run;
}

}  // namespace

TEST_CASE(
    "the swarm with its frames painted and its particles weighed on 2 or 3 threads gives "
    "the report of one thread, every estimate and measurement") {
  const auto one = run_swarm_small(1);
  REQUIRE(one.summary.frames > 0);
  REQUIRE(one.summary.measurements > 0);
  REQUIRE_FALSE(one.estimates.empty());
  for (const int threads : {2, 3}) {
    INFO(threads << " threads");
    const auto more = run_swarm_small(threads);
    CHECK(more.metrics == one.metrics);
    CHECK(more.summary.frames == one.summary.frames);
    CHECK(more.estimates == one.estimates);
    CHECK(more.measurements == one.measurements);
  }
}
