// `swarmloc replay`: a base station's log (record/log.hpp) run again through the base
// station's own loop (BaseStation, unchanged: sequence accounting, window, solve rate,
// assignment) with any estimator plugin, in log time, deterministically. Every received
// measurement is handed to the base at the instant it took it in; the base's steps happen at
// the instants it asks for; where the simulator scored, the replay scores against the same
// truth. Replaying a simulator's log with the plugin and params it ran with reproduces the
// run's scores.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "swarmloc/base/base_station.hpp"
#include "swarmloc/hal/result.hpp"
#include "swarmloc/harness/scoring.hpp"
#include "swarmloc/record/log.hpp"
#include "swarmloc/sim/report.hpp"

namespace swarmloc::harness {

struct ReplayOptions {
  std::string plugin;  // empty: the log's
  // A JSON object; empty: the log's params when the plugin is the log's, else {}.
  std::string params_json;
  std::function<void(double fraction, const std::string& what)> progress;
  // Paces log time to the wall clock (`swarmloc replay --realtime`, for the live view).
  bool realtime = false;
  // Called after every step of the base's loop with the log's truth nearest that instant
  // (null without): `swarmloc replay --view` reads the base station here.
  std::function<void(const base::BaseStation&, double now_s, const record::Truth*)> on_step;
};

struct ReplayResult {
  sim::Report report{"replay"};  // estimates, measurements (with truth), unit markers, metrics
  std::string scenario;          // the log's, "" for a base station's own log
  std::string experiment;        // "swarm", "network" or "" (no truth: nothing scored)
  std::string plugin, params_json;
  std::size_t unknown_units = 0;
  bool truncated = false;  // the log ended in a torn record (its writer was killed)
  std::uint64_t records = 0, received = 0, scored_instants = 0;
  double duration_s = 0;  // log time from the first record to the last
  base::BaseStats stats;
  std::vector<double> solve_s;  // wall time of each estimator run (the base's solve)
  double wall_s = 0;
  // With an estimator that gives smoothed estimates (estimator_abi.h smoothed()) and a log
  // with the truth: at each scoring instant, the estimator's last answer for that past instant
  // before it left its window (the non-causal, smoothed error; covariances not computed).
  bool has_smoothed = false;
  std::vector<sim::EstimateRecord> smoothed;
};

// A scoring instant is asked for again after each solve up to this long after it (log s).
inline constexpr double kSmoothedMaxLagS = 30.0;

// Runs the log through the chosen estimator. Errors: a log that cannot be read (naming the
// file and line) or an estimator that cannot be opened.
[[nodiscard]] hal::Result<ReplayResult> replay_log(const std::filesystem::path& log,
                                                   const ReplayOptions& options);

// report.json "metrics" of a replay: the swarm or network score, the replay's own figures.
[[nodiscard]] nlohmann::json replay_metrics(const ReplayResult& r);

}  // namespace swarmloc::harness
