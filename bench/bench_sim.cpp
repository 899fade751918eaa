// Simulator and transport costs: a 1080p camera frame must render in a few ms, a LiDAR beam
// cast and a message encode/decode must be negligible beside the 20 Hz / 10 Hz loops.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "swarmloc/sim/scenario.hpp"
#include "swarmloc/sim/world.hpp"
#include "swarmloc/transport/codec.hpp"
#include "swarmloc/transport/in_process.hpp"

using namespace swarmloc;

namespace {

sim::World fig31_world() {
  auto s =
      sim::find_scenario("fig-3.1", {std::filesystem::path(SWARMLOC_SOURCE_DIR) / "scenarios"});
  return std::move(s->build_world()).value();
}

void BM_RenderFrame(benchmark::State& state) {
  const auto format = state.range(0) == 0 ? hal::PixelFormat::uyvy : hal::PixelFormat::bgr24;
  const std::uint32_t bpp = format == hal::PixelFormat::uyvy ? 2 : 3;
  sim::World w = fig31_world();
  std::vector<std::uint8_t> buf(1920 * 1080 * bpp);
  std::mt19937_64 rng(1);
  for (auto _ : state) {
    auto st = w.render("S1", 0.3, buf, format, 1920 * bpp, rng);
    benchmark::DoNotOptimize(buf.data());
    if (!st) state.SkipWithError(st.error().message.c_str());
  }
  state.SetLabel(format == hal::PixelFormat::uyvy ? "uyvy 1920x1080" : "bgr24 1920x1080");
}
BENCHMARK(BM_RenderFrame)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_BeamCast(benchmark::State& state) {
  sim::World w = fig31_world();
  double a = 0;
  for (auto _ : state) {
    auto b = w.cast_beam("S1", a);
    benchmark::DoNotOptimize(b);
    a += 1e-4;
  }
}
BENCHMARK(BM_BeamCast)->Unit(benchmark::kMicrosecond);

void BM_SwarmBeamCast(benchmark::State& state) {
  auto s = sim::find_scenario("swarm", {std::filesystem::path(SWARMLOC_SOURCE_DIR) / "scenarios"});
  sim::World w = std::move(s->build_world()).value();
  for (auto _ : state) benchmark::DoNotOptimize(w.cast_beam("U05", 0.1));
}
BENCHMARK(BM_SwarmBeamCast)->Unit(benchmark::kMicrosecond);

void BM_SyntheticMeasurement(benchmark::State& state) {
  sim::World w = fig31_world();
  std::mt19937_64 rng(2);
  for (auto _ : state) benchmark::DoNotOptimize(sim::synthesize_measurement(w, "S1", "S2", rng));
}
BENCHMARK(BM_SyntheticMeasurement)->Unit(benchmark::kMicrosecond);

transport::Measurement sample() {
  transport::Measurement m;
  m.header = {"S1", 3, 1234, 56.25};
  m.target = "S2";
  m.rho = 2558.4;
  m.theta = -2.3623;
  m.sigma_rho = 10.0;
  m.sigma_theta = 0.002;
  return m;
}

void BM_EncodeDecodeMeasurement(benchmark::State& state) {
  const transport::Message m = sample();
  for (auto _ : state) {
    auto text = transport::encode(m);
    auto back = transport::decode(*text);
    benchmark::DoNotOptimize(back);
  }
}
BENCHMARK(BM_EncodeDecodeMeasurement)->Unit(benchmark::kMicrosecond);

void BM_InProcessPublishPoll(benchmark::State& state) {
  auto bus = transport::InProcessBus::create();
  auto base = bus->connect("base");
  auto unit = bus->connect("S1");
  std::size_t n = 0;
  (void)base->subscribe(transport::MessageKind::measurement, "",
                        [&](const transport::Message&) { ++n; });
  auto m = sample();
  for (auto _ : state) {
    ++m.header.seq;
    (void)unit->publish(m);
    base->poll(std::chrono::milliseconds{0});
  }
  benchmark::DoNotOptimize(n);
}
BENCHMARK(BM_InProcessPublishPoll)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
