#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <numbers>

#include "swarmloc/hal/units.hpp"

using swarmloc::hal::kPi;
using swarmloc::hal::wrap_angle;

TEST_CASE("units: wrap_angle keeps the half-open range from -pi to pi") {
  CHECK(wrap_angle(0.0) == 0.0);
  CHECK(wrap_angle(kPi) == -kPi);   // +π is not in the range
  CHECK(wrap_angle(-kPi) == -kPi);  // −π is
  // One ulp from ±π: the true result lies within an ulp of the ±π seam, so the rounded shift
  // may land on either side of it; either way inside the range and the same point on the circle.
  for (double a :
       {std::nextafter(-kPi, -4.0), std::nextafter(kPi, 0.0), std::nextafter(kPi, 4.0)}) {
    const double w = wrap_angle(a);
    CHECK(w >= -kPi);
    CHECK(w < kPi);
    CHECK(std::abs(w) == Approx(kPi).margin(1e-12));
  }
  // The thesis example (§3.4.2.2): 3π/4 − (−3π/4) is −π/2, not 3π/2.
  CHECK(wrap_angle(0.75 * kPi + 0.75 * kPi) == Approx(-0.5 * kPi));
}

TEST_CASE("units: wrap_angle takes large multiples of 2 pi and refuses no-angles") {
  for (double k : {1.0, -1.0, 7.0, -7.0, 1e6, -1e6}) {
    const double w = wrap_angle(0.25 + 2.0 * kPi * k);
    CHECK(w == Approx(0.25).margin(1e-6 * std::abs(k) + 1e-12));
    CHECK(w >= -kPi);
    CHECK(w < kPi);
  }
  for (double k : {3.0, -3.0, 101.0, -101.0}) {  // odd multiples of π land on −π, never +π
    const double w = wrap_angle(k * kPi);
    CHECK(w < kPi);
    CHECK(std::abs(w) == Approx(kPi).margin(1e-9));
  }
  CHECK(std::isnan(wrap_angle(std::numeric_limits<double>::quiet_NaN())));
  CHECK(std::isnan(wrap_angle(std::numeric_limits<double>::infinity())));
  CHECK(std::isnan(wrap_angle(-std::numeric_limits<double>::infinity())));
}
