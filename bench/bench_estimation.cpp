// Estimation benchmarks: the network solve of 1000 units / 4000 measurements (goal
// ≤ 10 ms on one core), the same through the plugin ABI, and the JSON contract both ways.
// `bench_estimation --write-problem FILE` writes that problem as `swarmloc estimate` input,
// for the end-to-end CLI timing (goal ≤ 100 ms including JSON):
//   bench_estimation --write-problem /tmp/p.json && time swarmloc estimate --input /tmp/p.json
//   --stats > /dev/null
#include <benchmark/benchmark.h>

#include <cstring>
#include <fstream>
#include <iostream>
#include <numbers>
#include <random>

#include "swarmloc/estimation/calibration.hpp"
#include "swarmloc/estimation/network.hpp"
#include "swarmloc/plugin_host/plugin.hpp"
#include "swarmloc/plugin_host/problem_json.hpp"

using namespace swarmloc;

namespace {

// 1000 units on a 25 × 40 grid, 2 m apart, random headings; each unit and its right and lower
// neighbours (and 65 diagonals) measure each other: 2000 mutual pairs = 4000 measurements.
// Every 20th unit is known. Measurements carry thesis-like noise (σρ 25 mm, σθ 0.002 rad).
estimation::Problem grid_problem() {
  constexpr int kRows = 25, kCols = 40;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> heading(-std::numbers::pi, std::numbers::pi);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<geometry::Pose2> truth;
  estimation::Problem p;
  for (int r = 0; r < kRows; ++r)
    for (int c = 0; c < kCols; ++c) {
      const int i = r * kCols + c;
      truth.push_back({2000.0 * c, 2000.0 * r, heading(rng)});
      estimation::UnitSpec u{"U" + std::to_string(i), std::nullopt};
      if (i % 20 == 0) u.pose = geometry::PoseGaussian{truth.back(), Eigen::Matrix3d::Zero()};
      p.units.push_back(u);
    }
  auto measure = [&](int a, int b) {
    for (auto [f, t] : {std::pair{a, b}, std::pair{b, a}}) {
      auto z = geometry::world_to_polar(truth[static_cast<std::size_t>(f)],
                                        truth[static_cast<std::size_t>(t)].position());
      p.measurements.push_back(
          {static_cast<std::uint32_t>(f), static_cast<std::uint32_t>(t), z.rho_mm + 25.0 * n01(rng),
           geometry::wrap_angle(z.theta_rad + 0.002 * n01(rng)), 25.0, 0.002, 0.0});
    }
  };
  for (int r = 0; r < kRows; ++r)
    for (int c = 0; c < kCols; ++c) {
      const int i = r * kCols + c;
      if (c + 1 < kCols) measure(i, i + 1);
      if (r + 1 < kRows) measure(i, i + kCols);
    }
  for (int d = 0; p.measurements.size() < 4000; ++d) {
    const int r = d % (kRows - 1), c = (d * 7) % (kCols - 1);
    measure(r * kCols + c, (r + 1) * kCols + c + 1);
  }
  return p;
}

const estimation::Problem& problem() {
  static const estimation::Problem p = grid_problem();
  return p;
}

void BM_NetworkSolve_1000Units_4000Measurements(benchmark::State& state) {
  const auto& p = problem();
  estimation::Solution last;
  for (auto _ : state) {
    last = estimation::solve_network(p);
    benchmark::DoNotOptimize(last);
  }
  int posed = 0;
  for (const auto& u : last.units) posed += u.resolution == estimation::Resolution::full_pose;
  state.counters["posed"] = posed;  // all 1000: the benchmark solves the whole network
  state.counters["units"] = static_cast<double>(p.units.size());
  state.counters["measurements"] = static_cast<double>(p.measurements.size());
}
BENCHMARK(BM_NetworkSolve_1000Units_4000Measurements)->Unit(benchmark::kMillisecond);

void BM_GaussianPlugin_1000Units_4000Measurements(benchmark::State& state) {
  auto est = plugin_host::Estimator::open("gaussian");
  if (!est) {
    state.SkipWithError(est.error().message.c_str());
    return;
  }
  const auto& p = problem();
  for (auto _ : state) benchmark::DoNotOptimize(est->solve(p));
}
BENCHMARK(BM_GaussianPlugin_1000Units_4000Measurements)->Unit(benchmark::kMillisecond);

void BM_ParseProblemJson_4000Measurements(benchmark::State& state) {
  const std::string text = plugin_host::problem_to_json(problem()).dump();
  for (auto _ : state) benchmark::DoNotOptimize(plugin_host::parse_problem(text));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * text.size()));
}
BENCHMARK(BM_ParseProblemJson_4000Measurements)->Unit(benchmark::kMillisecond);

void BM_WriteSolutionJson_1000Units(benchmark::State& state) {
  const auto sol = estimation::solve_network(problem());
  for (auto _ : state)
    benchmark::DoNotOptimize(plugin_host::solution_to_json("gaussian", problem(), sol).dump(2));
}
BENCHMARK(BM_WriteSolutionJson_1000Units)->Unit(benchmark::kMillisecond);

void BM_InterCalibrate(benchmark::State& state) {
  geometry::PoseGaussian k;
  k.mean = {2571.6, 1079.4, -0.8113};
  const estimation::Observation kc{2558.4, -2.3623, 25.0, 0.002}, ck{2563.0, -0.3651, 17.4, 0.002};
  for (auto _ : state) benchmark::DoNotOptimize(estimation::inter_calibrate(k, kc, ck));
}
BENCHMARK(BM_InterCalibrate);

void BM_CalibrateSensorPose_20Points(benchmark::State& state) {
  const geometry::Pose2 truth{-91.6, -104.2, -0.0074};
  std::vector<estimation::CalibrationPoint> pts;
  for (int i = 1; i <= 4; ++i)
    for (int j = -2; j <= 2; ++j) {
      const Eigen::Vector2d x{truth.x_mm + 609.6 * i, truth.y_mm + 609.6 * j};
      const auto z = geometry::world_to_polar(truth, x);
      pts.push_back({x, {z.rho_mm + 3.0, z.theta_rad - 0.001, 25.0, 0.002}});
    }
  for (auto _ : state)
    benchmark::DoNotOptimize(estimation::calibrate_sensor_pose(pts, {-100, -100, 0}));
}
BENCHMARK(BM_CalibrateSensorPose_20Points)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--write-problem") == 0) {
    std::ofstream out(argv[2]);
    out << plugin_host::problem_to_json(problem()).dump() << "\n";
    if (!out) {
      std::cerr << "bench_estimation: cannot write " << argv[2] << "\n";
      return 1;
    }
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
