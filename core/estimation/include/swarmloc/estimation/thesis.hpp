// The estimation scheme of thesis Chapter 4 (Yang 2020), one function per result:
//   individual landmark position, known or uncertain sensor pose ... eq. 4.18 / 4.35
//   collaborative landmark position from N units ................. eq. 4.41
//   merged range of a mutual pair ................................ eq. 4.47
//   inter-calibrated position and orientation of unit C .......... eq. 4.48, 4.52
//   collaborative pose of C from N known units ................... eq. 4.54, 4.56
//   repeated measurements of one pair (mean, σ²/N) ............... eq. 3.5, 3.6
// Lengths in mm, angles in rad; every angle result is wrapped to [-π, π).
//
// Covariances follow the thesis exactly where it gives them (the 2×2 position blocks and the
// φ variances). Where it is silent — the position/heading cross-covariance of an
// inter-calibrated pose, and any position/heading correlation of an uncertain sensor pose —
// the same first-order propagation is carried through, so the 3×3 result is the covariance of
// the linearised estimator and reduces to the thesis' blocks when those terms vanish.
#pragma once

#include <optional>
#include <span>

#include "swarmloc/geometry/gaussian.hpp"

namespace swarmloc::estimation {

// One range-bearing observation with its standard deviations (eq. 4.7: ρ and θ independent).
struct Observation {
  double rho_mm = 0.0;
  double theta_rad = 0.0;
  double sigma_rho_mm = 0.0;
  double sigma_theta_rad = 0.0;
};

// Eq. 3.5 / 3.6 generalised to unequal σ: the inverse-variance mean of repeated samples of
// one pair (circular for θ), with variances 1/Σ(1/σᵢ²) — σ²/N when all σ are equal.
// Precondition: at least one sample.
[[nodiscard]] Observation merge_repeated(std::span<const Observation> samples);

// Eq. 4.35 (and eq. 4.18 when `sensor.cov` is zero): the landmark position seen by one unit,
// x = s + ρ[cos β, sin β], β = φ + θ, Σ = J_g diag(σρ², σθ² + σφ²) J_gᵀ + Σ_s (+ the s–φ
// cross terms of `sensor.cov`, zero in the thesis).
[[nodiscard]] geometry::Gaussian2 individual_position(const geometry::PoseGaussian& sensor,
                                                      const Observation& z);

// Eq. 4.41: the inverse-covariance fusion of N individual estimates. nullopt when the summed
// information is singular.
[[nodiscard]] std::optional<geometry::Gaussian2> collaborative_position(
    std::span<const geometry::Gaussian2> individual);

// Eq. 4.47: ρ{1,C} = (ρ<1,C>/σ<1,C>² + ρ<C,1>/σ<C,1>²) / (1/σ<1,C>² + 1/σ<C,1>²).
struct MergedRange {
  double rho_mm = 0.0;
  double var_mm2 = 0.0;
};
[[nodiscard]] MergedRange merge_ranges(double rho_a_mm, double sigma_a_mm, double rho_b_mm,
                                       double sigma_b_mm);

// Inter-calibration of unit C with a known unit K (eq. 4.47, 4.48, 4.52): K measured C
// (`k_to_c`), C measured K (`c_to_k`). Position from the merged range along K's bearing,
// φ_C = π + φ_K + θ<K,C> − θ<C,K> with σ² = σθ<K,C>² + σφK² + σθ<C,K>².
[[nodiscard]] geometry::PoseGaussian inter_calibrate(const geometry::PoseGaussian& known,
                                                     const Observation& k_to_c,
                                                     const Observation& c_to_k);

// One known unit's contribution to the collaborative pose of C (eq. 4.54 / 4.56): `c_to_k`
// absent means C did not measure K back, so K contributes to the position only, with its own
// (unmerged) range — eq. 4.35/4.41.
struct PairwiseLink {
  geometry::PoseGaussian known;
  Observation k_to_c;
  std::optional<Observation> c_to_k;
};

struct CollaborativePose {
  geometry::PoseGaussian pose;  // for a position-only result φ is 0 and its row/column zero
  bool orientation_observed = false;
};

// Eq. 4.54 (position: inverse-covariance fusion of the per-link positions with merged ranges)
// and eq. 4.56 (orientation: inverse-variance fusion of the per-link φ on the circle). The
// cross-covariance is propagated through both linear fusions (links independent). nullopt
// when there is no link or the fused position information is singular.
[[nodiscard]] std::optional<CollaborativePose> collaborative_pose(
    std::span<const PairwiseLink> links);

}  // namespace swarmloc::estimation
