// The χ² distribution through the regularized incomplete gamma functions: P(χ²_k ≤ q) =
// P(k/2, q/2). Used to test residuals against the σ they claim (calibration) and for NEES
// bounds (accuracy).
#pragma once

namespace swarmloc::estimation {

// Regularized lower and upper incomplete gamma P(a, x) and Q(a, x) = 1 − P(a, x), a > 0.
// Each is computed directly (series below a + 1, continued fraction above), so a tail
// probability far below 1e-16 keeps its digits instead of becoming 1 − 1.
[[nodiscard]] double gamma_p(double a, double x);
[[nodiscard]] double gamma_q(double a, double x);

// P(χ²_dof ≥ q): the p-value of a cost q on dof degrees of freedom.
[[nodiscard]] inline double chi2_upper_tail(double q, double dof) {
  return gamma_q(0.5 * dof, 0.5 * q);
}

}  // namespace swarmloc::estimation
