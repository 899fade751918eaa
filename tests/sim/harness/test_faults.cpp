// Faults injected end to end: each through the scheduled fault list of the harness
// into the simulated device behind the HAL mock, with the real driver, runtime and base station
// on top. Each case shows that the unit recovers on its own (its counters say how), that every
// measurement before and after agrees with the world's truth AT ITS OWN TIMESTAMP (the world
// changes at the fault, so a value from before it reported later would not), and that the base
// station's sequence accounting lost and duplicated nothing: the faults below may destroy image
// times (no valid LiDAR/encoder sample at them, so no measurement and no sequence number), never
// a published measurement.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>

#include "support/sim_world.hpp"
#include "swarmloc/harness/harness.hpp"
#include "swarmloc/sim/world.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;

namespace {

constexpr double kLandmarkX = 2500, kLandmarkY = 300;

// One measuring unit S1 (an anchor) and a standalone landmark L1; a small camera keeps the
// render cheap (the detector and controller work in pixels of whatever size).
sim::World small_world() {
  sim::CameraModel cam;
  cam.width = 480;
  cam.height = 270;
  sim::World w(sim::Room{}, cam);
  sim::UnitSpec u;
  u.id = "S1";
  u.pose = {0, 0, 0.05};
  u.noise = *sim::noise_preset("thesis-S2");
  u.known = true;
  u.look.top = *sim::colour_by_name("cyan");
  u.look.bottom = *sim::colour_by_name("magenta");
  REQUIRE(w.add_unit(u).ok());
  test::add_landmark(w, "L1", {kLandmarkX, kLandmarkY}, "red", "blue");
  return w;
}

sim::FaultSpec fault(double at, sim::FaultType type) {
  sim::FaultSpec f;
  f.at_s = at;
  f.unit = "S1";
  f.type = type;
  f.origin = "test";
  return f;
}

struct Truth {  // the world from a clock time on
  double from_s;
  geometry::Pose2 unit;
  Eigen::Vector2d landmark = Eigen::Vector2d::Zero();
};

struct Rig {
  sim::World world = small_world();
  std::unique_ptr<harness::Harness> h;
  std::vector<transport::Measurement> got;
  std::vector<Truth> truth;

  explicit Rig(std::vector<sim::FaultSpec> faults) {
    harness::HarnessOptions o;
    o.faults = std::move(faults);
    o.seed = 3;
    auto made = harness::Harness::create(world, {{"S1", {"L1"}, 1000, true}}, o);
    if (!made) FAIL(made.error().message);
    h = std::move(made).value();
    REQUIRE(h->start().ok());
    h->runtime("S1").set_measurement_listener(
        [this](const transport::Measurement& m) { got.push_back(m); });
    truth.push_back({clock_s(), *world.unit_pose("S1"), {kLandmarkX, kLandmarkY}});
  }
  double clock_s() {
    return std::chrono::duration<double>(world.clock().now().time_since_epoch()).count();
  }
  void run_to(double world_s) {
    auto r = h->run_until([&] { return world.time_s() >= world_s; }, 1h);
    if (!r) FAIL(r.error().message);
  }
  // The world changes now: what was true before is no longer.
  void move_landmark(Eigen::Vector2d to) {
    REQUIRE(world.place_landmark("L1", to).ok());
    truth.push_back({clock_s(), truth.back().unit, to});
  }
  void turn_unit(double dphi) {
    auto p = truth.back().unit;
    p.phi_rad += dphi;
    REQUIRE(world.set_unit_pose("S1", p).ok());
    truth.push_back({clock_s(), p, truth.back().landmark});
  }
  const Truth& truth_at(double t) const {
    const Truth* best = &truth.front();
    for (const auto& x : truth)
      if (x.from_s <= t) best = &x;
    return *best;
  }
  std::size_t published_after(double world_s) {
    const double offset = clock_s() - world.time_s();
    return static_cast<std::size_t>(std::count_if(
        got.begin(), got.end(), [&](const auto& m) { return m.header.t - offset > world_s; }));
  }
  // Every measurement against the truth at its own image time; per epoch consecutive sequence
  // numbers and strictly increasing timestamps.
  void check_measurements() {
    REQUIRE(!got.empty());
    std::uint64_t epoch = got.front().header.epoch, seq = got.front().header.seq;
    double last_t = -1;
    for (const auto& m : got) {
      if (m.header.epoch != epoch) {
        CHECK(m.header.epoch > epoch);  // a restart starts a newer epoch at 0
        CHECK(m.header.seq == 0);
        epoch = m.header.epoch;
        seq = 0;
        last_t = -1;
      }
      INFO("seq " << m.header.seq << " t " << m.header.t);
      CHECK(m.header.seq == seq++);
      CHECK(m.header.t > last_t);
      last_t = m.header.t;
      const Truth& w = truth_at(m.header.t);
      const double rho = geometry::distance(w.unit.position(), w.landmark);
      const double theta =
          geometry::wrap_angle(geometry::bearing(w.unit.position(), w.landmark) - w.unit.phi_rad);
      CHECK(m.rho == Approx(rho).margin(4 * m.sigma_rho + 20));
      CHECK(m.theta == Approx(theta).margin(0.012));
    }
  }
  // The base accepted exactly what the unit published: nothing missing, nothing twice.
  void check_base(std::uint64_t restarts = 0) {
    (void)h->base().step();  // it reads what the units published in the last step
    const auto s = h->base().sequences().stats("S1", transport::MessageKind::measurement);
    CHECK(s.accepted == got.size());
    CHECK(s.duplicates == 0);
    CHECK(s.missing == 0);
    CHECK(s.abandoned == 0);
    CHECK(s.restarts == restarts);
    CHECK(h->base().stats().accepted == got.size());
  }
  const harness::FaultRecord& record(std::size_t i = 0) {
    REQUIRE(h->fault_records().size() > i);
    const auto& r = h->fault_records()[i];
    INFO(r.mechanism);
    REQUIRE(r.injected);
    REQUIRE(r.recovered_s.has_value());
    return r;
  }
};

}  // namespace

TEST_CASE(
    "fault: dropped, corrupt, garbled and late Dynamixel replies are retried by the bus, never "
    "read stale") {
  const auto kind = GENERATE(sim::FaultType::dxl_drop, sim::FaultType::dxl_corrupt,
                             sim::FaultType::dxl_corrupt_length, sim::FaultType::dxl_garbage,
                             sim::FaultType::dxl_late);
  INFO(sim::kind_name(kind));
  auto f = fault(3.0, kind);
  f.count = 5;
  f.delay_ms =
      6;  // past the ~5 ms reply window at 1 Mbaud: the reply arrives after the retry went out
  Rig rig({f});
  rig.run_to(2.99);
  rig.turn_unit(
      0.04);  // the head must move at the fault: an encoder value from before it is wrong after
  rig.run_to(6.0);
  const auto& r = rig.record();
  CHECK(*r.recovery_s() < 1.5);
  const auto bus = rig.h->devices("S1").servo_bus().stats();
  INFO(r.mechanism);
  if (kind == sim::FaultType::dxl_garbage)
    CHECK(bus.drained_bytes + bus.corrupt_replies + bus.stray_packets >
          0);  // skipped past the junk
  else
    CHECK(bus.retries >= 2);  // 5 bad replies: one read failed outright, others were retried
  CHECK(rig.h->runtime("S1").stats().device_errors ==
        0);  // below the 5-in-a-row servo-gone threshold
  CHECK(rig.published_after(3.5) >= 5);
  rig.check_measurements();
  rig.check_base();
}

TEST_CASE(
    "fault: a servo overload shutdown is noticed by its alert bit, the servo rebooted and "
    "re-configured") {
  const auto kind =
      GENERATE(sim::FaultType::dxl_overload, sim::FaultType::dxl_overheat);  // both Shutdown bits
  INFO(sim::kind_name(kind));
  Rig rig({fault(3.0, kind)});
  rig.run_to(2.99);
  rig.turn_unit(0.05);  // only a servo with torque can re-centre the landmark
  rig.run_to(7.0);
  const auto& r = rig.record();
  const auto& st = rig.h->runtime("S1").stats();
  CHECK(st.servo_hardware_errors >= 1);
  CHECK(st.servo_reboots == 1);
  CHECK(st.recoveries == 1);
  CHECK(rig.h->devices("S1").servo_twin().torque_on());
  CHECK(rig.h->devices("S1").servo_twin().peek(dxl::reg::hardware_error_status.address, 1) == 0);
  CHECK(rig.h->runtime("S1").state() == runtime::State::active);
  CHECK(*r.recovery_s() < 2.5);
  CHECK_THAT(r.mechanism, Catch::Contains("1 servo reboots"));
  CHECK(rig.published_after(3.5) >= 5);
  rig.check_measurements();
  rig.check_base();
}

TEST_CASE(
    "fault: a locked-up LiDAR is power-cycled through POWER_EN and no reading from before it "
    "passes as fresh") {
  const auto kind = GENERATE(sim::FaultType::lidar_hang, sim::FaultType::lidar_stuck_busy);
  INFO(sim::kind_name(kind));
  Rig rig({fault(3.0, kind)});
  rig.run_to(3.0);
  // Radially away by 600 mm (same bearing): a pre-lock-up reading reported later reads 600 mm
  // short.
  const double k = (std::hypot(kLandmarkX, kLandmarkY) + 600) / std::hypot(kLandmarkX, kLandmarkY);
  rig.move_landmark({kLandmarkX * k, kLandmarkY * k});
  rig.run_to(7.0);
  const auto& r = rig.record();
  CHECK(rig.h->devices("S1").lidar().stats().recoveries >= 1);
  CHECK_FALSE(rig.h->devices("S1").lidar_twin().locked_up());
  CHECK(rig.h->devices("S1").lidar_twin().stats().power_ups >= 1);
  CHECK(*r.recovery_s() < 2.0);
  // What it may destroy: the images of the lock-up (no LiDAR sample around them), ~10 per s.
  CHECK(r.images_dropped <= static_cast<std::uint64_t>(*r.recovery_s() * 10 + 4));
  CHECK(rig.published_after(3.5) >= 5);
  rig.check_measurements();
  rig.check_base();
}

TEST_CASE("fault: a LiDAR NACK storm is ridden out and measuring resumes when it ends") {
  auto f = fault(3.0, sim::FaultType::lidar_nack_every);
  f.every = 2;
  f.duration_s = 1.0;
  Rig rig({f});
  rig.run_to(3.0);
  const double k = (std::hypot(kLandmarkX, kLandmarkY) - 400) / std::hypot(kLandmarkX, kLandmarkY);
  rig.move_landmark({kLandmarkX * k, kLandmarkY * k});
  rig.run_to(7.0);
  const auto& r = rig.record();
  CHECK(rig.h->devices("S1").lidar_twin().stats().nacks >= 5);
  CHECK(*r.recovered_s >= 4.0);  // not before the storm ended
  CHECK(*r.recovery_s() < 3.0);
  CHECK(rig.published_after(4.5) >= 5);
  rig.check_measurements();
  rig.check_base();
}

TEST_CASE("fault: lost camera frames leave a sequence gap and the unit measures on") {
  // 4 frames (133 ms) fit in the runtime's frame wait (two detector periods, 200 ms); a longer
  // gap is a frame timeout (below).
  auto f = fault(3.0, sim::FaultType::camera_drop);
  f.count = 4;
  Rig rig({f});
  rig.run_to(2.99);
  rig.turn_unit(-0.03);
  rig.run_to(6.0);
  const auto& r = rig.record();
  CHECK(rig.h->devices("S1").camera().stats().dropped == 4);
  CHECK(rig.h->runtime("S1").stats().device_errors == 0);
  CHECK(*r.recovery_s() < 1.5);
  CHECK(rig.published_after(3.5) >= 5);
  rig.check_measurements();
  rig.check_base();
}

TEST_CASE(
    "fault: frames lost for longer than the frame wait are timeouts, counted, not a device error") {
  auto f = fault(3.0, sim::FaultType::camera_drop);
  f.count = 12;  // 400 ms: two frame waits go by without a frame
  Rig rig({f});
  rig.run_to(6.0);
  const auto& rt = rig.h->runtime("S1");
  CHECK(rig.h->devices("S1").camera().stats().dropped == 12);
  CHECK(rt.stats().frame_timeouts >= 1);
  CHECK(rt.stats().camera_reopens == 0);  // fewer than camera.reopen_after_timeouts in a row
  CHECK(rt.stats().device_errors == 0);
  CHECK(rt.stats().recoveries == 0);
  CHECK(*rig.record().recovery_s() < 1.5);
  rig.check_measurements();
  rig.check_base();
}

TEST_CASE(
    "fault: a capture queue error (EIO) restarts streaming in place, the unit never leaves "
    "active") {
  Rig rig({fault(3.0, sim::FaultType::camera_queue_error)});
  rig.run_to(2.99);
  rig.turn_unit(-0.03);
  rig.run_to(6.0);
  const auto& r = rig.record();
  const auto& rt = rig.h->runtime("S1");
  CHECK(rig.h->devices("S1").camera().stats().stream_restarts == 1);
  CHECK(rig.h->devices("S1").session()->stats().stream_restarts ==
        1);  // what `unit --json` reports
  CHECK(rt.stats().device_errors == 0);
  CHECK(rt.stats().recoveries == 0);
  CHECK_THAT(r.mechanism, Catch::Contains("1 stream restarts, 0 unit recoveries"));
  CHECK(*r.recovery_s() < 1.5);
  CHECK(rig.published_after(3.5) >= 5);
  rig.check_measurements();
  rig.check_base();
}

TEST_CASE(
    "fault: a camera that stalls without an unplug is reopened by the camera session after its "
    "timeouts in a row") {
  Rig rig({fault(3.0, sim::FaultType::camera_stall)});
  rig.run_to(3.0);
  rig.turn_unit(0.04);  // it comes back to a changed scene
  rig.run_to(3.5);
  auto& dev = rig.h->devices("S1");
  CHECK(dev.camera().stalled());
  CHECK(rig.h->runtime("S1").state() == runtime::State::active);  // silence is not an error
  rig.run_to(8.0);
  const auto& r = rig.record();
  const auto& rt = rig.h->runtime("S1");
  CHECK_FALSE(dev.camera().stalled());
  // camera.reopen_after_timeouts (5) deadlines of two detector periods each, then a reopen.
  CHECK(rt.stats().frame_timeouts == 5);
  CHECK(rt.stats().camera_reopens == 1);
  CHECK(dev.session()->stats().timeout_reopens == 1);
  CHECK(rt.stats().device_errors == 0);
  CHECK(rt.stats().recoveries == 0);
  CHECK_THAT(r.mechanism, Catch::Contains("after 5 timeouts: 1 reopens, 0 unit recoveries"));
  CHECK(*r.recovery_s() < 3.0);
  CHECK(rig.published_after(4.5) >= 5);
  rig.check_measurements();
  rig.check_base();
}

TEST_CASE(
    "fault: an unplugged camera puts the unit in error, and it reconnects by itself once "
    "replugged") {
  auto f = fault(3.0, sim::FaultType::camera_unplug);
  f.duration_s = 1.5;
  Rig rig({f});
  rig.run_to(3.0);
  rig.turn_unit(0.04);  // it comes back to a changed scene
  rig.run_to(4.4);
  CHECK(rig.h->runtime("S1").state() == runtime::State::error);
  rig.run_to(8.0);
  const auto& r = rig.record();
  CHECK(rig.h->runtime("S1").state() == runtime::State::active);
  CHECK(rig.h->runtime("S1").stats().recoveries == 1);
  CHECK(*r.recovered_s >= 4.5);
  CHECK(*r.recovery_s() < 1.5 + 2.5);  // retried once a second, then re-acquired
  CHECK(rig.published_after(4.5) >= 5);
  rig.check_measurements();
  rig.check_base();
}

TEST_CASE(
    "fault: a unit process killed and restarted comes back under a new epoch, the base loses "
    "nothing it published") {
  Rig rig({fault(3.0, sim::FaultType::process_restart)});
  rig.run_to(2.99);
  const std::uint64_t epoch0 = rig.h->runtime("S1").epoch();
  const std::size_t before = rig.got.size();
  REQUIRE(before >= 3);
  rig.run_to(3.01);
  rig.turn_unit(0.03);
  rig.run_to(9.0);
  const auto& r = rig.record();
  CHECK(rig.h->runtime("S1").epoch() > epoch0);
  CHECK(rig.h->runtime("S1").stats().measurements + before ==
        rig.got.size());  // the listener survived the restart
  CHECK_THAT(r.mechanism, Catch::Contains("base saw 1 restart(s)"));
  CHECK(*r.recovery_s() < 5.0);  // re-configure, the next schedule from the base, re-acquire
  rig.check_measurements();
  rig.check_base(1);
}

TEST_CASE("fault: the report lists each fault, when its unit recovered and what it cost") {
  auto late = fault(2.0, sim::FaultType::dxl_late);
  late.delay_ms = 8;
  Rig rig({late, fault(4.0, sim::FaultType::lidar_hang)});
  rig.run_to(7.0);
  const std::string j = harness::faults_json(rig.h->fault_records());
  INFO(j);
  CHECK_THAT(j, Catch::Contains(R"("device":"dynamixel")"));
  CHECK_THAT(j, Catch::Contains(R"("kind":"late")"));
  CHECK_THAT(j, Catch::Contains(R"("kind":"hang")"));
  CHECK_THAT(j, Catch::Contains(R"("recovery_s":)"));
  CHECK_THAT(j, Catch::Contains("POWER_EN power cycles"));
  CHECK_FALSE(j.find(R"("recovered_s":null)") != std::string::npos);
}

TEST_CASE(
    "fault: a fault on a unit the harness does not run is refused, naming where it was written") {
  sim::World world = small_world();
  harness::HarnessOptions o;
  auto f = fault(1.0, sim::FaultType::lidar_hang);
  f.unit = "S7";
  f.origin = "x.yaml: faults[2]";
  o.faults = {f};
  auto h = harness::Harness::create(world, {{"S1", {"L1"}, 10, true}}, o);
  REQUIRE_FALSE(h.ok());
  CHECK_THAT(h.error().message,
             Catch::Contains("x.yaml: faults[2].unit: 'S7' is not a measuring unit"));
}

TEST_CASE("fault: a unit process restarted before its first measurement starts measuring") {
  Rig rig({fault(1.0, sim::FaultType::process_restart)});
  rig.run_to(9.0);
  CHECK(rig.h->runtime("S1").epoch() > 0);
  CHECK(rig.published_after(1.0) >= 5);
}
