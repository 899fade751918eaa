// Steps <-> bearing mapping (thesis §3.2.3, §3.4.2.2).
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "swarmloc/dynamixel/angle.hpp"

using namespace swarmloc::dxl;
constexpr double kPi = std::numbers::pi;

TEST_CASE("the default zero step 2048 maps 0..4095 onto -pi (included) to pi (excluded)") {
  const AngleMap m;
  CHECK(m.to_rad(2048) == 0.0);
  CHECK(m.to_rad(0) == Approx(-kPi));
  CHECK(m.to_rad(4095) == Approx(kPi - kPi / 2048));
  CHECK(m.to_rad(3072) == Approx(kPi / 2));
  CHECK(m.to_rad(1024) == Approx(-kPi / 2));
}

TEST_CASE("per-unit zero steps of the thesis shift the mapping") {
  const AngleMap s1(2037), s2(2052);
  CHECK(s1.to_rad(2037) == 0.0);
  CHECK(s2.to_rad(2052) == 0.0);
  CHECK(s1.to_rad(2048) == Approx(11 * kPi / 2048));
  CHECK(s2.to_rad(2048) == Approx(-4 * kPi / 2048));
  // The far end wraps rather than leaving [-pi, pi).
  CHECK(s1.to_rad(2037 + 2048) == Approx(-kPi));
  CHECK(s1.to_rad(4095) < kPi);
}

TEST_CASE("every step round-trips through the angle") {
  for (std::int32_t zero : {2048, 2037, 2052, 0}) {
    const AngleMap m(zero);
    for (std::int32_t s = 0; s < kStepsPerRevolution; ++s) {
      const double a = m.to_rad(s);
      REQUIRE(a >= -kPi);
      REQUIRE(a < kPi);
      REQUIRE(m.to_position_steps(a) == s);
    }
  }
}

TEST_CASE("multi-turn readings wrap, the unwrapped angle keeps the turns") {
  const AngleMap m;
  CHECK(m.to_rad(2048 + 4096 * 3) == Approx(0.0).margin(1e-12));
  CHECK(m.to_rad(2048 - 4096 * 2 + 1024) == Approx(kPi / 2));
  CHECK(m.to_unwrapped_rad(2048 + 4096) == Approx(2 * kPi));
}

TEST_CASE("wrap_angle returns -pi (included) to pi (excluded) and differences go the short way") {
  CHECK(wrap_angle(kPi) == Approx(-kPi));
  CHECK(wrap_angle(-kPi) == Approx(-kPi));
  CHECK(wrap_angle(3 * kPi / 2) == Approx(-kPi / 2));
  CHECK(wrap_angle(-7 * kPi) == Approx(-kPi));
  CHECK(wrap_angle(0.1 + 20 * kPi) == Approx(0.1));
  CHECK(angle_difference(kPi - 0.1, -kPi + 0.1) == Approx(-0.2));
  CHECK(angle_difference(-kPi + 0.1, kPi - 0.1) == Approx(0.2));
}

TEST_CASE("extended goal picks the multi-turn step nearest to the present position") {
  const AngleMap m;
  // Present: 2 turns + 4000 steps (just below +pi); target just above -pi: go forward 196.
  const std::int64_t present = 2 * 4096 + 4000;
  const double target = m.to_rad(100);
  CHECK(m.extended_goal_steps(target, present) == 3 * 4096 + 100);
  CHECK(m.extended_goal_steps(m.to_rad(4000), present) == present);
}

TEST_CASE("position-mode moves across the 4095/0 endpoint go the long way round") {
  CHECK(crosses_endpoint(4000, 100));  // short way: +196 steps over the endpoint
  CHECK(crosses_endpoint(100, 4000));
  CHECK_FALSE(crosses_endpoint(1000, 3000));
  CHECK_FALSE(crosses_endpoint(2048, 2048));
  CHECK(AngleMap::steps_for(kPi / 2) == 1024);
  CHECK(AngleMap::steps_for(-kRadPerStep * 3) == -3);
}
