// LIDAR-Lite v3 driver against its register-level simulator.
//  - BM_LidarMeasureManualClock: driver + mock bus + simulator CPU per measurement, with the
//    acquisition and bus time on a ManualClock (so sleeping costs nothing); the simulated
//    rate (measurements per simulated second) is reported as sim_rate_hz.
//  - BM_LidarMeasureRealTime: the same on the SystemClock with 400 kHz wire time, i.e. the
//    rate a host sustains when it really waits for each acquisition.
//  - BM_LidarMeasureOverMcp2221: the driver over the MCP2221 HID command set, emulated.
#include <benchmark/benchmark.h>

#include "swarmloc/hal/mcp2221_i2c.hpp"
#include "swarmloc/hal/mock/mock_gpio.hpp"
#include "swarmloc/hal/mock/mock_i2c.hpp"
#include "swarmloc/hal/mock/mock_mcp2221.hpp"
#include "swarmloc/lidar_lite_v3/lidar_lite_v3.hpp"
#include "swarmloc/lidar_lite_v3/sim/lidar_lite_v3_sim.hpp"
#include "swarmloc/sensing/sensor_characterization.hpp"

using namespace swarmloc;

namespace {

void run(benchmark::State& state, hal::Clock& clock, hal::I2cBus& bus,
         lidar::sim::LidarLiteV3Sim& sim, lidar::Preset preset) {
  const auto s1 = sensing::thesis_characterization("S1").value();
  sim.set_unit_model({s1.lidar.k, s1.lidar.b, s1.lidar.sigma_cm});
  sim.set_true_range_mm(3000);
  lidar::LidarConfig cfg;
  cfg.preset = preset;
  lidar::LidarLiteV3 dev(bus, clock, cfg);
  if (!dev.initialize()) {
    state.SkipWithError("initialize failed");
    return;
  }
  const auto t0 = clock.now();
  std::int64_t n = 0;
  for (auto _ : state) {
    auto m = dev.measure();
    if (!m) {
      state.SkipWithError(m.error().describe().c_str());
      return;
    }
    benchmark::DoNotOptimize(m->distance_cm);
    ++n;
  }
  const double sim_s = std::chrono::duration<double>(clock.now() - t0).count();
  state.counters["sim_rate_hz"] = sim_s > 0 ? static_cast<double>(n) / sim_s : 0;
  state.counters["bias_corrections"] = static_cast<double>(dev.stats().bias_corrections);
}

void BM_LidarMeasureManualClock(benchmark::State& state) {
  hal::ManualClock clock;
  hal::mock::MockI2cBus bus(clock);
  bus.set_logging(false);
  bus.set_bus_speed_hz(400'000);
  lidar::sim::LidarLiteV3Sim sim(clock);
  bus.attach(sim);
  run(state, clock, bus, sim, static_cast<lidar::Preset>(state.range(0)));
}
BENCHMARK(BM_LidarMeasureManualClock)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->ArgName("preset");

void BM_LidarMeasureRealTime(benchmark::State& state) {
  auto& clock = hal::SystemClock::instance();
  hal::mock::MockI2cBus bus(clock);
  bus.set_logging(false);
  bus.set_bus_speed_hz(400'000);
  lidar::sim::LidarLiteV3Sim sim(clock);
  bus.attach(sim);
  run(state, clock, bus, sim, lidar::Preset::balanced);
}
BENCHMARK(BM_LidarMeasureRealTime)->UseRealTime()->MinTime(1.0);

void BM_LidarMeasureOverMcp2221(benchmark::State& state) {
  hal::ManualClock clock;
  hal::mock::MockI2cBus downstream(clock);
  downstream.set_logging(false);
  lidar::sim::LidarLiteV3Sim sim(clock);
  downstream.attach(sim);
  hal::mock::Mcp2221Emulator emu(downstream);
  auto hid = emu.make_device();
  hid->set_logging(false);
  hal::Mcp2221I2c bus(std::move(hid), clock, "emulated");
  run(state, clock, bus, sim, lidar::Preset::balanced);
}
BENCHMARK(BM_LidarMeasureOverMcp2221);

}  // namespace

BENCHMARK_MAIN();
