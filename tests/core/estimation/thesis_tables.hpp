// Thesis §5.3 (inter-calibration experiment), Tables 5.2–5.6, N = 1 rows, as data for the
// tests of the core equations and of the gaussian plugin.
//
// Transcription error in Table 5.2: Trial 3's Sensor 1 pose reads [4621.5, 1539.0, -2.4650],
// but with it Table 5.3's ground truth is not reproduced (|S2 − S1| = 4716.0 mm, not 4663.9)
// and the inter-calibrated v of Table 5.4 comes out 281.7 mm instead of 102.1. With the two
// middle digits of y swapped, 1359.0, ρ{1,2} = 4664.0 and θ<2,1> = 1.3387 match Table 5.3 and
// Table 5.4's row follows to rounding. (Table 5.3's own θ<1,2> for Trial 3, −0.4323, is a
// second slip: the pose gives −0.4023, which is also what Table 5.6's ε = μ − truth implies,
// −0.4034 − (−0.0011). Likewise Trial 2's −0.8659 should be −0.8645 by both Table 5.2 and
// Table 5.6.)
#pragma once

#include <array>

namespace thesis {

struct InterCalibrationRow {
  int trial;
  double s1_x, s1_y, s1_phi;       // Table 5.2, Sensor 1 (Trial 3 corrected)
  double s2_x, s2_y, s2_phi;       // Table 5.2, Sensor 2 (calibrated "truth")
  double rho_12, rho_21, rho_m12;  // Table 5.5, N = 1: ρm<1,2>, ρm<2,1>, merged ρm{1,2}
  double theta_12, theta_21;       // Table 5.6, N = 1
  double u, v, phi;                // Table 5.4, N = 1: inter-calibrated pose of Sensor 2
};

inline constexpr double kTable52Trial3PrintedY = 1539.0;

inline constexpr std::array<InterCalibrationRow, 5> kRows{{
    {1, 2571.6, 1079.4, -0.8113, 11.2, 1151.5, 0.3435, 2558.4, 2563.0, 2561.5, -2.3623, -0.3651,
     11.5, 1161.5, 0.3330},
    {2, 3480.8, 2540.9, -1.8989, 6.4, 1160.6, 0.3371, 3720.1, 3747.8, 3737.4, -0.8652, 0.0414, 6.5,
     1163.3, 0.3361},
    {3, 4621.5, 1359.0, -2.4650, 131.8, 95.8, -1.0644, 4673.2, 4653.8, 4659.9, -0.4034, 1.3376,
     134.3, 102.1, -1.0645},
    {4, 6752.7, 889.9, -2.1762, 124.5, 102.8, -1.0685, 6758.2, 6664.9, 6686.4, -0.8483, 1.1842,
     112.1, 108.9, -1.0672},
    {5, 9420.6, 2919.9, -1.8347, 120.7, 104.6, -1.070, 10044.6, 9840.9, 9888.6, -1.0124, 1.3606,
     -42.4, 50.1, -1.0662},
}};

// Table 5.3 ground truth (ρ{1,2}, θ<1,2>, θ<2,1>) as printed.
struct GroundTruth {
  double rho, theta_12, theta_21;
};
inline constexpr std::array<GroundTruth, 5> kTable53{{
    {2561.5, -2.3584, -0.3717},
    {3738.6, -0.8659, 0.0410},
    {4663.9, -0.4323, 1.3387},
    {6674.7, -0.8472, 1.1867},
    {9716.7, -1.0129, 1.3635},
}};

// σ's for the merged range: eq. 4.47 weighs ρ<1,2> by σ<2,1>²/(σ<1,2>² + σ<2,1>²). The
// thesis' σ(d) come from Fig. 3.16, which is only plotted, so σ<1,2> is fixed at 25 mm
// (≈ 2.5 cm) and σ<2,1> chosen so that eq. 4.47 gives Table 5.5's ρm{1,2}.
inline constexpr double kSigmaRho12 = 25.0;
inline double sigma_rho_21(const InterCalibrationRow& r) {
  const double w = (r.rho_m12 - r.rho_21) / (r.rho_12 - r.rho_21);  // weight of ρ<1,2>
  return kSigmaRho12 * __builtin_sqrt(w / (1.0 - w));
}
inline constexpr double kSigmaTheta = 0.002;  // "mostly within 0.002 rad" (§3.4.2.2)

// Rounding budget of a Table 5.4 entry: every input is printed to 0.1 mm / 1e-4 rad, so the
// pose may differ from the printed one by half a unit of each, propagated: position by
// 0.05 (S1) + 0.05 (ρm) + 0.05 (output) + ρ·(0.5e-4 + 0.5e-4) (φ1 and θ<1,2> turn the ray);
// orientation by 3 × 0.5e-4 (φ1, θ<1,2>, θ<2,1>) + 0.5e-4 (output).
inline double position_tolerance_mm(const InterCalibrationRow& r) {
  return 0.15 + r.rho_m12 * 1e-4;
}
inline constexpr double kPhiTolerance = 2e-4;

}  // namespace thesis
