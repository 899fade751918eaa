// Speed and accuracy of the `joint` estimator.
//   cmake -DSWARMLOC_BENCHMARKS=ON ...; build bench_joint and the estimator plugins, then
//   taskset -c 0 build/<dir>/bin/bench_joint
// Speed: 1000 units / 4000 measurements (40 × 25 grid, 2 m spacing, random headings, four
// anchors), the whole plugin call through the loader: initialisation, Levenberg-Marquardt and
// marginal covariances. Target ≤ 100 ms on one core.
// Accuracy: 500-trial Monte-Carlo runs whose counters are RMSE/√CRLB and NEES per dof (ideal 1),
// for `joint`, robust `joint` with 5 % outliers, and `gaussian` beside them.
#include <benchmark/benchmark.h>

#include <random>

#include "swarmloc/accuracy/accuracy.hpp"
#include "swarmloc/accuracy/networks.hpp"
#include "swarmloc/plugin_host/plugin.hpp"

using namespace swarmloc;

namespace {

plugin_host::Estimator open_or_skip(benchmark::State& state, std::string_view name,
                                    std::string_view params, bool& ok) {
  auto e = plugin_host::Estimator::open(name, params);
  ok = e.ok();
  if (!ok) {
    state.SkipWithError(e.error().describe().c_str());
    return std::move(plugin_host::Estimator::open("joint").value());
  }
  return std::move(e.value());
}

void BM_JointSolve(benchmark::State& state, const char* params) {
  const accuracy::Network net = accuracy::grid_network(40, 25, 2000.0, 65, 7);
  std::mt19937_64 rng(1);
  const estimation::Problem problem = accuracy::sample_problem(net.problem, net.truth, rng);
  auto e = plugin_host::Estimator::open("joint", params);
  if (!e) {
    state.SkipWithError(e.error().describe().c_str());
    return;
  }
  for (auto _ : state) {
    auto solution = e->solve(problem);
    if (!solution) {
      state.SkipWithError(solution.error().describe().c_str());
      return;
    }
    benchmark::DoNotOptimize(solution->units.data());
  }
  state.counters["units"] = static_cast<double>(problem.units.size());
  state.counters["measurements"] = static_cast<double>(problem.measurements.size());
}

void BM_Accuracy(benchmark::State& state, const accuracy::Network& net, const char* plugin,
                 const char* params, double outliers) {
  bool ok = false;
  auto e = std::make_shared<plugin_host::Estimator>(open_or_skip(state, plugin, params, ok));
  if (!ok) return;
  accuracy::MonteCarloOptions o;
  o.trials = 500;
  o.seed = 99;
  o.outliers.fraction = outliers;
  for (auto _ : state) {
    auto r = accuracy::run_monte_carlo(
        net.problem, net.truth, [e](const estimation::Problem& p) { return e->solve(p); }, o);
    if (!r) {
      state.SkipWithError(r.error().describe().c_str());
      return;
    }
    state.counters["rmse_over_sqrt_crlb"] = r->ratio_position;
    state.counters["rmse_mm"] = r->rmse_position_mm;
    state.counters["nees_per_dof"] = r->nees_per_dof;
    state.counters["nees_band_lo"] = r->nees_per_dof_low;
    state.counters["nees_band_hi"] = r->nees_per_dof_high;
    state.counters["nodes_in_band"] = r->nodes_nees_in_band;
    state.counters["nodes"] = static_cast<double>(r->nodes.size());
    state.counters["failed"] = r->failed_trials;
  }
}

const accuracy::Network& fig31() {
  static const accuracy::Network n = accuracy::fig31_network();
  return n;
}
const accuracy::Network& random50() {
  static const accuracy::Network n = accuracy::random_network(50, 4);
  return n;
}

}  // namespace

BENCHMARK_CAPTURE(BM_JointSolve, grid1000, "{}")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_JointSolve, grid1000_no_covariance, R"({"covariance": false})")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_JointSolve, grid1000_cauchy, R"({"loss": "cauchy"})")
    ->Unit(benchmark::kMillisecond);

BENCHMARK_CAPTURE(BM_Accuracy, fig31_joint, fig31(), "joint", "{}", 0.0)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Accuracy, fig31_gaussian, fig31(), "gaussian", "{}", 0.0)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Accuracy, random50_joint, random50(), "joint", "{}", 0.0)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Accuracy, random50_joint_cauchy_5pct_outliers, random50(), "joint",
                  R"({"loss": "cauchy"})", 0.05)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Accuracy, random50_gaussian, random50(), "gaussian", "{}", 0.0)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Accuracy, random50_gaussian_5pct_outliers, random50(), "gaussian", "{}", 0.05)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
