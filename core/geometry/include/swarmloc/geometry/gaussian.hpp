// Gaussians in 2-D (positions) and 3-D (poses), and their information-form fusion (thesis
// eq. 4.39/4.41: the product of independent Gaussian densities).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <span>

#include "swarmloc/geometry/pose2.hpp"

namespace swarmloc::geometry {

struct Gaussian2 {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
};

// A pose with its 3×3 covariance over (x, y, φ). The φ residual of any test against it must
// be wrapped (angle_diff), never subtracted.
struct PoseGaussian {
  Pose2 mean;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();

  [[nodiscard]] Gaussian2 position() const { return {mean.position(), cov.topLeftCorner<2, 2>()}; }
  [[nodiscard]] double phi_var() const { return cov(2, 2); }
};

// Eq. 4.41: x = (Σ Σᵢ⁻¹)⁻¹ Σ Σᵢ⁻¹ xᵢ, Σ = (Σ Σᵢ⁻¹)⁻¹. Returns nullopt when the summed
// information is not positive definite (no estimate, or all of them degenerate in one
// direction). An estimate with a singular covariance (an exact one) is handled by a
// pseudo-inverse-free rule: if any estimate is exact, the first exact one is returned.
[[nodiscard]] std::optional<Gaussian2> fuse_gaussians(std::span<const Gaussian2> estimates);

// True when `cov` is symmetric (to a relative 1e-9) and positive semi-definite.
[[nodiscard]] bool is_covariance(const Eigen::Matrix2d& cov);
[[nodiscard]] bool is_covariance(const Eigen::Matrix3d& cov);

// Squared Mahalanobis distance of `truth` from the estimate (the NEES of one trial), with the
// φ residual wrapped. Uses an LDLT solve; a singular cov gives +inf unless the residual is 0.
[[nodiscard]] double nees(const Gaussian2& estimate, const Eigen::Vector2d& truth);
[[nodiscard]] double nees(const PoseGaussian& estimate, const Pose2& truth);

}  // namespace swarmloc::geometry
