// π and the angle wrapping every layer shares (devices below core, core/geometry above).
// Angles live in the half-open [-π, π) of thesis §3.4.2.2: θ' = ((θ + π) mod 2π) − π, with a
// floored modulo so that negative angles wrap too. Header-only: the estimator plugins and the
// device drivers use it without linking the HAL library.
#pragma once

#include <cmath>
#include <limits>
#include <numbers>

namespace swarmloc::hal {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;

// In [-π, π): +π maps to −π. NaN and ±∞ (no angle) give NaN.
[[nodiscard]] inline double wrap_angle(double theta_rad) noexcept {
  if (!std::isfinite(theta_rad)) return std::numeric_limits<double>::quiet_NaN();
  // fmod keeps the sign of the dividend: shift a negative remainder by one period.
  double r = std::fmod(theta_rad + kPi, kTwoPi);
  if (r < 0.0) r += kTwoPi;
  r -= kPi;
  // Rounding (a remainder of 2π − ε after the shift) can land exactly on +π.
  return r >= kPi ? -kPi : r;
}

}  // namespace swarmloc::hal
