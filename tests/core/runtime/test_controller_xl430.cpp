// The servo controller driving the XL430 driver over the Protocol 2.0 bus into the
// packet-level XL430 simulator: the same bytes the real head would see.
#include <catch2/catch.hpp>
#include <cmath>
#include <deque>
#include <numbers>

#include "swarmloc/control/servo_controller.hpp"
#include "swarmloc/dynamixel/bus.hpp"
#include "swarmloc/dynamixel/sim/sim_bus.hpp"
#include "swarmloc/dynamixel/sim/sim_stream.hpp"
#include "swarmloc/runtime/xl430_head.hpp"

using namespace swarmloc;
using namespace swarmloc::control;
using namespace std::chrono_literals;

TEST_CASE("track converges on a stationary target through the XL430 simulator") {
  hal::ManualClock clock;
  dxl::sim::SimBus sim;
  sim.add(1).set_present_position_steps(2048);
  dxl::sim::SimStream stream(sim, clock, 57600);
  dxl::BusOptions opts;
  opts.baud = 57600;
  opts.adapter_latency = 1ms;
  opts.margin = 2ms;
  dxl::Bus bus(stream, clock, opts);
  dxl::Xl430 xl(bus, 1);
  REQUIRE(xl.set_torque(true).ok());
  runtime::Xl430HeadServo head(xl);

  MeasurementBuffer encoder(BufferConfig{2s, 100ms, 1ms, 4096.0});
  ControllerConfig cfg;
  ServoController ctl(head, encoder, cfg);
  const double steps_per_rad = 4096 / (2 * std::numbers::pi);
  const double target = 2048 + 0.25 * steps_per_rad;  // 14 deg left
  const double focal = 960 / std::tan(cfg.hfov_rad / 2);

  struct Pending {
    vision::Detection d;
    hal::TimePoint ready;
  };
  std::deque<Pending> pending;
  auto next_frame = clock.now();
  const auto end = clock.now() + 3s;
  while (clock.now() < end) {
    const auto tick = clock.now() + 20ms;  // 50 Hz encoder polling at 57600 baud
    REQUIRE(sample_encoder(head, encoder, clock).ok());
    if (clock.now() >= next_frame) {
      next_frame += 33333us;
      const double rel = (target - encoder.newest().value) / steps_per_rad;
      vision::Detection d;
      d.timestamp = encoder.newest().t;
      const double a = std::atan((cfg.centre_column_px - 959.5) / focal) - rel;
      d.detected = std::abs(a) < cfg.hfov_rad / 2;
      d.x = 959.5 + focal * std::tan(a);
      pending.push_back({d, clock.now() + 40ms});
    }
    while (!pending.empty() && pending.front().ready <= clock.now()) {
      auto r = ctl.update(pending.front().d, clock.now());
      REQUIRE(r.ok());
      pending.pop_front();
    }
    clock.advance_to(tick);
  }
  CHECK(ctl.mode() == ControlMode::track);
  auto pos = xl.present_position_steps();
  REQUIRE(pos.ok());
  CHECK(std::abs(*pos - target) <= 2.0);
}
