// Swarm time: how close ClockSync gets to the base's clock, and what one sample costs.
// Accuracy figures come out as counters (error_median_ms, error_p95_ms, error_max_ms): each
// iteration runs a 30-minute link trial (exchanges at the client's pace, 100 ppm drift, the error
// read just before each exchange) with a new seed, and the counters pool every iteration's errors.
//   Arg 0: leg jitter in ms (each leg 5 ms + U[0, jitter)): 10 gives 20 ms +- 10 ms round trips
//   Arg 1: 1 = all jitter on the unit->base leg (asymmetric queueing)
//   Arg 2: outlier percent (one leg held 200 ms more)
#include <benchmark/benchmark.h>

#include <vector>

#include "swarmloc/timesync/clock_sync.hpp"
#include "swarmloc/timesync/link_trial.hpp"

using namespace swarmloc::timesync;

namespace {

void BM_SyncError(benchmark::State& state) {
  std::vector<double> errors;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    LinkTrialSpec spec;
    spec.leg_jitter_s = static_cast<double>(state.range(0)) * 1e-3;
    spec.one_sided = state.range(1) != 0;
    spec.outlier_fraction = static_cast<double>(state.range(2)) / 100.0;
    spec.seed = seed++;
    const auto r = run_link_trial(spec);
    errors.insert(errors.end(), r.errors_s.begin(), r.errors_s.end());
    benchmark::DoNotOptimize(r.errors_s.data());
  }
  state.counters["error_median_ms"] = abs_quantile(errors, 0.5) * 1e3;
  state.counters["error_p95_ms"] = abs_quantile(errors, 0.95) * 1e3;
  state.counters["error_max_ms"] = abs_quantile(errors, 1.0) * 1e3;
  state.counters["readings"] = static_cast<double>(errors.size());
}
BENCHMARK(BM_SyncError)
    ->Args({10, 0, 0})   // 20 ms +- 10 ms round trip
    ->Args({2, 0, 0})    // a quiet wired LAN: 10 ms +- 2 ms
    ->Args({10, 1, 0})   // the same jitter all on one leg
    ->Args({10, 0, 10})  // 10 % of exchanges delayed 200 ms
    ->Iterations(20)
    ->Unit(benchmark::kMillisecond);

// The cost of one sample: the percentile and the weighted refit over the 32-sample window.
void BM_SyncAddSample(benchmark::State& state) {
  ClockSync sync;
  double tau = 0;
  for (auto _ : state) {
    tau += 2.0;
    benchmark::DoNotOptimize(sync.add({tau, tau + 3600.01, tau + 3600.0105, tau + 0.02}));
  }
}
BENCHMARK(BM_SyncAddSample);

}  // namespace
BENCHMARK_MAIN();
