#include <catch2/catch.hpp>

#include <cmath>

#include "swarmloc/sim/world.hpp"

using namespace swarmloc::sim;

namespace {
World two_units(double dx) {
  World w;
  UnitSpec a;
  a.id = "S1";
  a.noise = *noise_preset("thesis-S1");
  UnitSpec b;
  b.id = "S2";
  b.pose = {dx, 0, std::numbers::pi};
  b.noise = *noise_preset("thesis-S2");
  REQUIRE(w.add_unit(a).ok());
  REQUIRE(w.add_unit(b).ok());
  return w;
}
}  // namespace

TEST_CASE("sim: thesis noise is the unit files' and S1 is noisier than S2") {
  const auto s1 = *noise_preset("thesis-S1"), s2 = *noise_preset("thesis-S2");
  // configs/sensors/thesis-S1.yaml: 1.3 cm at 1014.4 mm, 1.7 cm at 2033 mm, 7.5 cm at 404.8 mm.
  CHECK(s1.lidar.sigma_reading_cm(1014.4) == Approx(1.3));
  CHECK(s1.lidar.sigma_reading_cm(1507.2) == Approx(1.3 + 0.4 * 492.8 / 1018.6));
  CHECK(s1.lidar.sigma_reading_cm(0) == Approx(7.5));  // constant beyond the ends
  CHECK(s1.angle.sigma_at(1219.2) == Approx(0.0018));
  CHECK(s1.weak_return_rate == Approx(0.01));
  CHECK(s2.weak_return_rate == Approx(0.002));
  for (double d : {1000.0, 3000.0, 6000.0, 9000.0})
    CHECK(s1.range_sigma_mm(d) > s2.range_sigma_mm(d));
  CHECK(s1.servo_zero_step == 2037);
  CHECK(s2.servo_zero_step == 2052);
  // f1(x) = 0.1007x + 2.6578 inverted.
  CHECK(s1.distance_mm_from_cm(0.1007 * 3000 + 2.6578) == Approx(3000));
  CHECK_FALSE(noise_preset("S3").ok());
}

TEST_CASE("sim: a beam centred on a landmark reads the distance to its surface") {
  World w = two_units(3000);
  auto b = w.cast_beam("S1", 0.0);
  REQUIRE(b.ok());
  CHECK(b->hit == "S2");
  CHECK_FALSE(b->weak);
  CHECK(b->landmark_fraction == Approx(1.0));
  CHECK(b->range_mm == Approx(3000 - kLandmarkRadiusMm).margin(1.0));
}

TEST_CASE("sim: a beam half off the landmark mixes in the wall behind it and reads long") {
  World w = two_units(9000);  // beam is 72 mm wide at 9 m, the landmark 106 mm
  const double edge = std::atan(kLandmarkRadiusMm / 9000.0);
  auto b = w.cast_beam("S1", edge);
  REQUIRE(b.ok());
  CHECK(b->landmark_fraction > 0.0);
  CHECK(b->landmark_fraction < 1.0);
  CHECK(b->range_mm > 9000);  // positive bias (§5.1.2): the wall is at x = 12000
  auto miss = w.cast_beam("S1", 0.05);
  REQUIRE(miss.ok());
  CHECK(miss->hit.empty());
  CHECK(miss->range_mm == Approx(12000 / std::cos(0.05)).epsilon(0.01));
}

TEST_CASE("sim: a unit's own landmark never blocks its beam") {
  World w = two_units(2000);
  auto b = w.cast_beam("S2", 0.0);  // S2 faces S1
  REQUIRE(b.ok());
  CHECK(b->hit == "S1");
  CHECK(b->range_mm == Approx(2000 - kLandmarkRadiusMm).margin(1.0));
}

TEST_CASE("sim: two LiDARs firing straight at each other interfere, one at a time do not") {
  World w = two_units(4000);
  REQUIRE(w.set_lidar_firing("S2", true).ok());
  REQUIRE(w.set_head_angle("S2", 0.0).ok());
  CHECK(w.cast_beam("S1", 0.0)->interfered);
  REQUIRE(w.set_head_angle("S2", 0.2).ok());  // S2 looks elsewhere
  CHECK_FALSE(w.cast_beam("S1", 0.0)->interfered);
  REQUIRE(w.set_head_angle("S2", 0.0).ok());
  REQUIRE(w.set_lidar_firing("S2", false).ok());
  CHECK_FALSE(w.cast_beam("S1", 0.0)->interfered);
}

TEST_CASE(
    "sim: LiDAR readings follow d_M = k d + b with the unit's sigma, weak returns read 1 cm") {
  World w = two_units(3053);
  const UnitSpec& s1 = *w.unit("S1");
  auto beam = *w.cast_beam("S1", 0.0);
  std::mt19937_64 rng(7);
  double sum = 0, sum2 = 0;
  int n = 0, weak = 0;
  for (int i = 0; i < 4000; ++i) {
    const double v = w.lidar_reading_cm(s1, beam, rng);
    if (v == 1) {
      ++weak;  // S1's occasional weak cylinder return (§5.1.2)
      continue;
    }
    sum += v;
    sum2 += v * v;
    ++n;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  // Rate 1 % scaled by (3 m / 5 m)^2: about 14 of 4000.
  CHECK(weak >= 3);
  CHECK(weak <= 35);
  CHECK(mean == Approx(0.1007 * 3000 + 2.6578).margin(0.3));
  CHECK(sd == Approx(s1.noise.lidar.sigma_reading_cm(3000)).epsilon(0.1));
  beam.weak = true;
  CHECK(w.lidar_reading_cm(s1, beam, rng) == 1);
}

TEST_CASE("sim: synthetic measurements are unbiased within a few mm and quantized to servo steps") {
  World w = two_units(4000);
  std::mt19937_64 rng(3);
  double err = 0;
  int good = 0;
  for (int i = 0; i < 300; ++i) {
    auto m = synthesize_measurement(w, "S2", "S1", rng);
    REQUIRE(m.ok());
    if (m->weak) continue;
    err += m->rho_mm - m->true_rho_mm;
    ++good;
    const double steps = m->theta_rad / (std::numbers::pi / 2048);
    CHECK(steps == Approx(std::round(steps)).margin(1e-6));
    CHECK(m->sigma_rho_mm ==
          Approx(noise_preset("thesis-S2")->range_sigma_mm(m->rho_mm - kLandmarkRadiusMm))
              .epsilon(0.05));
  }
  CHECK(std::abs(err / good) < 6.0);
  CHECK(std::abs(synthesize_measurement(w, "S1", "S2", rng)->true_theta_rad) < 1e-12);
}

TEST_CASE("sim: a robot carries its landmark at (-220.8, 0) and stops to turn at corners") {
  SpeedProfile prof;
  prof.max_speed_mm_s = 100;
  prof.accel_mm_s2 = 100;
  auto path = Path::zigzag({0, 0}, 1000, 609.6, 3, prof);
  REQUIRE(path.ok());
  CHECK(path->waypoints().size() == 6);
  CHECK(path->pose_at(0).phi_rad == Approx(std::numbers::pi / 2));
  // Accelerates, cruises at the maximum speed, never exceeds it.
  double vmax = 0;
  for (double t = 0; t < path->duration_s(); t += 0.1) vmax = std::max(vmax, path->speed_at(t));
  CHECK(vmax == Approx(100));
  // First leg: 1 s accel + 9 s cruise + 1 s decel = 11 s, then standing still at the corner.
  CHECK(path->pose_at(11.0).y_mm == Approx(1000).margin(1e-6));
  CHECK(path->speed_at(11.2) == 0.0);
  const auto end = path->pose_at(1e6);
  CHECK(end.x_mm == Approx(1219.2));
  CHECK(end.y_mm == Approx(1000));

  World w;
  LandmarkSpec l;
  l.id = "L1";
  l.carrier = Carrier{*path, kRobotMountMm, 0.0};
  REQUIRE(w.add_landmark(l).ok());
  // Facing +y at the start, the landmark sits 220.8 mm behind the robot.
  CHECK(w.landmark_position("L1")->y() == Approx(-220.8));
  w.advance(std::chrono::seconds{5});
  CHECK(w.time_s() == Approx(5.0));
  CHECK(w.landmark_position("L1")->y() == Approx(path->pose_at(5).y_mm - 220.8));
  // Seen from a unit's own clock 2 s ahead (Harness::in_unit_time), the robot is further on;
  // without it, the world clock again.
  swarmloc::hal::ManualClock unit_clock(w.clock().now() + std::chrono::seconds{2});
  w.set_view_clock(&unit_clock);
  CHECK(w.time_s() == Approx(7.0));
  CHECK(w.landmark_position("L1")->y() == Approx(path->pose_at(7).y_mm - 220.8));
  w.set_view_clock(nullptr);
  CHECK(w.time_s() == Approx(5.0));
}

TEST_CASE("sim: unknown ids and duplicate ids are refused by name") {
  World w = two_units(1000);
  UnitSpec dup;
  dup.id = "S1";
  CHECK_THAT(w.add_unit(dup).error().message, Catch::Contains("'S1'"));
  CHECK_THAT(w.cast_beam("S9", 0).error().message, Catch::Contains("'S9'"));
  CHECK_THAT(w.set_head_angle("S9", 0).error().message, Catch::Contains("'S9'"));
}
