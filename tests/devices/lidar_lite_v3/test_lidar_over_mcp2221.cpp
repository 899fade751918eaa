// The same driver over the MCP2221A HID command set (emulated) as over the mock bus: the
// bridge must keep the LIDAR-Lite's STOP-separated framing.
#include <catch2/catch.hpp>

#include "swarmloc/hal/mcp2221_i2c.hpp"
#include "swarmloc/hal/mock/mock_gpio.hpp"
#include "swarmloc/hal/mock/mock_i2c.hpp"
#include "swarmloc/hal/mock/mock_mcp2221.hpp"
#include "swarmloc/lidar_lite_v3/lidar_lite_v3.hpp"
#include "swarmloc/lidar_lite_v3/sim/lidar_lite_v3_sim.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;

TEST_CASE("lidar over mcp2221: measurements, address change and recovery work through the bridge") {
  hal::ManualClock clock;
  hal::mock::MockI2cBus downstream(clock, "behind-bridge");
  hal::mock::MockGpioLine power(clock, "POWER_EN");
  lidar::sim::LidarLiteV3Sim sim(clock, 0xabcd, 3);
  sim.follow_power_line(power);
  sim.set_unit_model(lidar::sim::UnitModel{0.1, 0.0, hal::InterpolatedTable(0.0)});
  downstream.attach(sim);
  hal::mock::Mcp2221Emulator emu(downstream);
  hal::Mcp2221I2c bus(emu.make_device(), clock, "emulated");
  REQUIRE(bus.set_speed_hz(400'000).ok());

  lidar::LidarConfig cfg;
  cfg.address = 0x66;
  cfg.failures_before_recovery = 2;
  lidar::LidarLiteV3 dev(bus, clock, cfg, &power);
  REQUIRE(dev.initialize().ok());
  CHECK(sim.acknowledges(0x66));
  CHECK(dev.probe()->unit_id == 0xabcd);

  sim.set_true_range_mm(4321);
  auto m = dev.measure();
  REQUIRE(m.ok());
  CHECK(m->valid);
  CHECK(m->distance_cm == 432);
  for (const auto& t : downstream.log()) CHECK_FALSE(t.repeated_start);
  CHECK(sim.stats().repeated_start_reads == 0);

  sim.inject(lidar::sim::Fault{lidar::sim::FaultKind::hang_after, 0});
  CHECK_FALSE(dev.measure().ok());
  CHECK_FALSE(dev.measure().ok());  // second failure: power cycle through POWER_EN
  CHECK(dev.stats().recoveries == 1);
  auto again = dev.measure();
  REQUIRE(again.ok());
  CHECK(again->distance_cm == 432);
  CHECK(sim.acknowledges(0x66));
}
