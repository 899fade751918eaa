#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <numbers>

#include "swarmloc/geometry/angle.hpp"
#include "swarmloc/geometry/pose2.hpp"

using namespace swarmloc::geometry;

TEST_CASE("wrap_angle maps onto the half-open range from -pi to pi") {
  CHECK(wrap_angle(0.0) == 0.0);
  CHECK(wrap_angle(kPi) == Approx(-kPi));  // +π is outside the half-open range
  CHECK(wrap_angle(-kPi) == Approx(-kPi));
  CHECK(wrap_angle(3 * kPi / 2) == Approx(-kPi / 2));
  CHECK(wrap_angle(-3 * kPi / 2) == Approx(kPi / 2));
  CHECK(wrap_angle(7 * kTwoPi + 0.25) == Approx(0.25));
  CHECK(wrap_angle(-7 * kTwoPi - 0.25) == Approx(-0.25));
  for (double a = -20.0; a < 20.0; a += 0.137) {
    const double w = wrap_angle(a);
    CHECK(w >= -kPi);
    CHECK(w < kPi);
    CHECK(std::remainder(w - a, kTwoPi) == Approx(0.0).margin(1e-12));
  }
}

TEST_CASE("angle_diff is the wrapped difference of the thesis example") {
  // §3.4.2.2: subtracting −3π/4 from 3π/4 gives −π/2, not 3π/2.
  CHECK(angle_diff(3 * kPi / 4, -3 * kPi / 4) == Approx(-kPi / 2));
  CHECK(angle_diff(-3.13, 3.13) == Approx(kTwoPi - 6.26));
}

TEST_CASE("inverse-variance fusion of angles straddling +-pi gives +-pi and not 0") {
  const std::array<AngleGaussian, 2> e{{{3.13, 1e-4}, {-3.13, 1e-4}}};
  const auto f = fuse_angles(e);
  CHECK(std::abs(f.mean_rad) == Approx(kPi).margin(1e-9));
  CHECK(f.var_rad2 == Approx(0.5e-4));
}

TEST_CASE("angle fusion weights by inverse variance on the circle") {
  // 179° with σ² = 1 and −179° with σ² = 3: mean is 179° + (2°·1/4) = 179.5°.
  const double d = kPi / 180.0;
  const std::array<AngleGaussian, 2> e{{{179 * d, 1.0}, {-179 * d, 3.0}}};
  const auto f = fuse_angles(e);
  CHECK(f.mean_rad == Approx(179.5 * d));
  CHECK(f.var_rad2 == Approx(0.75));
  // Order does not matter.
  const std::array<AngleGaussian, 2> r{{e[1], e[0]}};
  CHECK(fuse_angles(r).mean_rad == Approx(f.mean_rad));
}

TEST_CASE("an exact angle estimate dominates the fusion") {
  const std::array<AngleGaussian, 2> e{{{0.3, 0.1}, {0.5, 0.0}}};
  const auto f = fuse_angles(e);
  CHECK(f.mean_rad == 0.5);
  CHECK(f.var_rad2 == 0.0);
}

TEST_CASE("circular_mean handles wrap-around and reports an undefined mean") {
  const std::array<double, 3> a{3.1, -3.1, 3.0};
  CHECK(std::abs(circular_mean(a)) > 3.0);
  const std::array<double, 2> opposite{0.0, kPi};
  CHECK(std::isnan(circular_mean(opposite)));
  const std::array<double, 2> w{1.0, 3.0};
  const std::array<double, 2> b{0.0, kPi / 2};
  CHECK(circular_mean(b, w) == Approx(std::atan2(3.0, 1.0)));
}

TEST_CASE("polar_to_world and world_to_polar are inverse by eq. 4.11 and 3.7") {
  const Pose2 s{100.0, -50.0, 2.5};
  const RangeBearing r{1234.5, 1.9};
  const auto x = polar_to_world(s, r);
  const auto back = world_to_polar(s, x);
  CHECK(back.rho_mm == Approx(r.rho_mm));
  CHECK(back.theta_rad == Approx(r.theta_rad));
  // β = φ + θ = 4.4 rad, beyond π: the bearing back is wrapped.
  const RangeBearing r2{10.0, 3.0};
  CHECK(world_to_polar(s, polar_to_world(s, r2)).theta_rad == Approx(3.0));
}

TEST_CASE("geometry re-exports the one wrap_angle and pi of the HAL") {
  CHECK(&wrap_angle == &swarmloc::hal::wrap_angle);
  CHECK(kPi == std::numbers::pi);
  CHECK(std::isnan(wrap_angle(std::nan(""))));
}

TEST_CASE("a pose maps points of its frame into the world, distance and bearing between points") {
  const Pose2 robot{1000.0, 500.0, kPi / 2};                    // facing +y
  const Eigen::Vector2d mount = robot.to_world({-220.8, 0.0});  // the landmark behind it
  CHECK(mount.x() == Approx(1000.0).margin(1e-9));
  CHECK(mount.y() == Approx(500.0 - 220.8));
  CHECK(distance(robot.position(), mount) == Approx(220.8));
  CHECK(bearing(robot.position(), mount) == Approx(-kPi / 2));
  CHECK(bearing({0.0, 0.0}, {-1.0, 0.0}) == Approx(kPi));  // not wrapped
}
