// `swarmloc replay`: a base station's log through the base station's loop and an estimator,
// end to end (read, decode, window, solves, scoring). The log is $SWARMLOC_REPLAY_LOG (e.g.
// the log.jsonl of `swarmloc sim --scenario swarm --out DIR`: 300 s of 20 units), else the
// checked-in small log. Counters: the log's seconds replayed per wall second, solves per run.
//   Arg: the plugin (0 tracker, 1 joint, 2 gaussian)
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "swarmloc/harness/replay.hpp"

namespace {

std::filesystem::path log_file() {
  if (const char* env = std::getenv("SWARMLOC_REPLAY_LOG")) return env;
  return std::filesystem::path(SWARMLOC_SOURCE_DIR) / "tests/data/swarm-small.log.jsonl";
}

void BM_Replay(benchmark::State& state) {
  const char* plugins[] = {"tracker", "joint", "gaussian"};
  swarmloc::harness::ReplayOptions o;
  o.plugin = plugins[state.range(0)];
  double log_s = 0, solves = 0;
  for (auto _ : state) {
    auto r = swarmloc::harness::replay_log(log_file(), o);
    if (!r) {
      state.SkipWithError(r.error().describe().c_str());
      return;
    }
    log_s += r->duration_s;
    solves = static_cast<double>(r->solve_s.size());
  }
  state.SetLabel(std::string(o.plugin) + " " + log_file().filename().string());
  state.counters["log_s_per_s"] = benchmark::Counter(log_s, benchmark::Counter::kIsRate);
  state.counters["solves"] = solves;
}
BENCHMARK(BM_Replay)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
