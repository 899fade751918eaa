// Angles on the circle (thesis §3.4.2.2): every angle lives in [-π, π), every difference is
// wrapped, and angles are averaged on the circle, never by plain arithmetic across ±π.
#pragma once

#include <cmath>
#include <numbers>
#include <span>

#include "swarmloc/hal/units.hpp"

namespace swarmloc::geometry {

// π and θ' = ((θ + π) mod 2π) − π (§3.4.2.2), in [-π, π) with +π mapped to −π: one definition
// for every layer, in the HAL's header so the device drivers below core share it.
using hal::kPi;
using hal::kTwoPi;
using hal::wrap_angle;

// Wrapped a − b: the signed shortest rotation from b to a, in [-π, π). The thesis example:
// angle_diff(3π/4, −3π/4) = −π/2, not 3π/2.
[[nodiscard]] inline double angle_diff(double a_rad, double b_rad) noexcept {
  return wrap_angle(a_rad - b_rad);
}

// One angle with its variance (rad²).
struct AngleGaussian {
  double mean_rad = 0.0;
  double var_rad2 = 0.0;
};

// Inverse-variance fusion of independent angle estimates (thesis eq. 3.6 and 4.56) done on
// the circle: the weighted residuals are taken relative to a reference angle (the first
// estimate), wrapped, averaged and added back, so 3.13 and −3.13 fuse to ±π, not 0. For
// estimates within a few σ of each other (the regime where the Gaussian model holds) this is
// the exact inverse-variance mean; the variance is 1 / Σ 1/σᵢ².
// Preconditions: at least one estimate; every variance > 0 (a zero variance makes that
// estimate exact: it is returned as is, with variance 0).
[[nodiscard]] AngleGaussian fuse_angles(std::span<const AngleGaussian> estimates);

// Weighted circular mean atan2(Σ wᵢ sin θᵢ, Σ wᵢ cos θᵢ), for samples spread over the circle
// (where the residual form above would depend on the reference). Returns NaN when the
// resultant vanishes (e.g. two opposite angles with equal weight): the mean is undefined.
[[nodiscard]] double circular_mean(std::span<const double> angles_rad,
                                   std::span<const double> weights = {});

}  // namespace swarmloc::geometry
