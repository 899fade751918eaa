// Cost per solve of the `smoother` estimator on a moving swarm.
//   cmake -DSWARMLOC_BENCHMARKS=ON ...; build bench_smoother and the estimator plugins, then
//   taskset -c 0 build/<dir>/bin/bench_smoother
// A synthetic swarm like the `swarm` scenario: N unknown robots on random tours at 100 mm/s
// (straight legs, on-the-spot turns at 1 rad/s) over a field whose area grows with N (20 units
// on 10 m × 10 m), four exact anchors at its corners, and every robot reading its three
// nearest nodes at 2 Hz each (σρ 25 mm, σθ 0.01 rad). The base hands the plugin the last 5 s
// each second; 30 s are solved before the timing starts, so the window is full and the
// marginalization prior in place, and every timed iteration is the next second's solve
// through the loader. Targets ≤ 20 ms at 20 units, ≤ 200 ms at 200, on one core.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "swarmloc/plugin_host/plugin.hpp"

using namespace swarmloc;

namespace {

constexpr double kPi = std::numbers::pi;

struct Robot {
  double x, y, phi;
  double gx = 0.0, gy = 0.0;  // the tour's next waypoint
};

// The swarm's readings over [0, duration) with the robots' tours, at 10 Hz steps.
struct Swarm {
  estimation::Problem base;
  std::vector<estimation::Measurement> all;

  Swarm(int n, double duration) {
    const double side = 10000.0 * std::sqrt(n / 20.0);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0.0, side);
    std::normal_distribution<double> n01(0.0, 1.0);
    const double corners[4][2] = {{0, 0}, {side, 0}, {side, side}, {0, side}};
    for (int a = 0; a < 4; ++a) {
      geometry::PoseGaussian p{};
      p.mean.x_mm = corners[a][0];
      p.mean.y_mm = corners[a][1];
      p.mean.phi_rad = 0.25 * kPi + 0.5 * kPi * a;
      base.units.push_back({"A" + std::to_string(a), p});
    }
    std::vector<Robot> robots;
    for (int i = 0; i < n; ++i) {
      base.units.push_back({"R" + std::to_string(i), std::nullopt});
      robots.push_back({u(rng), u(rng), kPi * (2.0 * u(rng) / side - 1.0), u(rng), u(rng)});
    }
    const double dt = 0.1;
    for (int step = 0; step * dt < duration; ++step) {
      const double t = step * dt;
      for (int i = -4; i < n; ++i) {
        // i < 0: the anchors read too, as the scenario's known units do.
        const int a = i < 0 ? i + 4 : 0;
        Robot anchor{corners[a][0], corners[a][1], 0.25 * kPi + 0.5 * kPi * a};
        Robot& r = i < 0 ? anchor : robots[static_cast<std::size_t>(i)];
        if (i >= 0 && std::hypot(r.gx - r.x, r.gy - r.y) < 100.0) {
          r.gx = u(rng);
          r.gy = u(rng);
        }
        const double want = std::atan2(r.gy - r.y, r.gx - r.x);
        double turn = std::remainder(want - r.phi, 2.0 * kPi);
        if (i < 0) {
          // An anchor stays where it is.
        } else if (std::abs(turn) > 0.05) {  // turn on the spot, then drive
          r.phi = std::remainder(r.phi + std::clamp(turn, -dt, dt), 2.0 * kPi);
        } else {
          r.x += 100.0 * dt * std::cos(r.phi);
          r.y += 100.0 * dt * std::sin(r.phi);
        }
        // Each robot reads its three nearest nodes, one of them every 0.1 s in turn (2 Hz
        // each over a cycle of 0.5 s, one slot of five idle while it aims).
        if (step % 5 == 4) continue;
        std::vector<std::pair<double, int>> near;
        for (int k = 0; k < 4 + n; ++k) {
          if (k == 4 + i) continue;
          double kx, ky;
          if (k < 4) {
            kx = corners[k][0];
            ky = corners[k][1];
          } else {
            kx = robots[static_cast<std::size_t>(k - 4)].x;
            ky = robots[static_cast<std::size_t>(k - 4)].y;
          }
          near.push_back({std::hypot(kx - r.x, ky - r.y), k});
        }
        std::partial_sort(near.begin(), near.begin() + 3, near.end());
        const auto& [range, to] = near[static_cast<std::size_t>(step % 5 % 3)];
        if (range < 300.0) continue;  // the tours cross: robots that close are touching
        const double tx = to < 4 ? corners[to][0] : robots[static_cast<std::size_t>(to - 4)].x;
        const double ty = to < 4 ? corners[to][1] : robots[static_cast<std::size_t>(to - 4)].y;
        estimation::Measurement m;
        m.from = static_cast<std::uint32_t>(4 + i);
        m.to = static_cast<std::uint32_t>(to);
        m.sigma_rho_mm = 25.0;
        m.sigma_theta_rad = 0.01;
        m.rho_mm = std::hypot(tx - r.x, ty - r.y) + m.sigma_rho_mm * n01(rng);
        m.theta_rad = std::remainder(
            std::atan2(ty - r.y, tx - r.x) - r.phi + m.sigma_theta_rad * n01(rng), 2.0 * kPi);
        m.t_s = t;
        all.push_back(m);
      }
    }
  }

  // The base's problem at time t: the readings of the last 5 s.
  [[nodiscard]] estimation::Problem at(double t) const {
    estimation::Problem p = base;
    for (const auto& m : all)
      if (m.t_s <= t && m.t_s > t - 5.0) p.measurements.push_back(m);
    p.t_s = t;
    return p;
  }
};

void BM_SmootherSolve(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  constexpr double kWarmup = 30.0;
  const Swarm swarm(n, kWarmup + 200.0);
  auto e = plugin_host::Estimator::open("smoother");
  if (!e) {
    state.SkipWithError(e.error().describe().c_str());
    return;
  }
  for (double t = 1.0; t <= kWarmup; t += 1.0) {
    if (!e->solve(swarm.at(t))) {
      state.SkipWithError("a warm-up solve failed");
      return;
    }
  }
  double t = kWarmup;
  std::size_t readings = 0, estimated = 0;
  for (auto _ : state) {
    state.PauseTiming();
    t += 1.0;
    const estimation::Problem p = swarm.at(t);
    readings = p.measurements.size();
    state.ResumeTiming();
    auto solution = e->solve(p);
    if (!solution) {
      state.SkipWithError(solution.error().describe().c_str());
      return;
    }
    benchmark::DoNotOptimize(solution->units.data());
    estimated = 0;
    for (const auto& u : solution->units)
      if (u.resolution != estimation::Resolution::unresolved) ++estimated;
  }
  state.counters["units"] = n;
  state.counters["estimated"] = static_cast<double>(estimated) - 4.0;  // the anchors echoed
  state.counters["readings_in_window"] = static_cast<double>(readings);
}

}  // namespace

BENCHMARK(BM_SmootherSolve)->Arg(20)->Iterations(60)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SmootherSolve)->Arg(50)->Iterations(10)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SmootherSolve)->Arg(200)->Iterations(3)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
