#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

#include "swarmloc/geometry/gaussian.hpp"

namespace swarmloc::geometry {

std::optional<Gaussian2> fuse_gaussians(std::span<const Gaussian2> estimates) {
  if (estimates.empty()) return std::nullopt;
  Eigen::Matrix2d info = Eigen::Matrix2d::Zero();
  Eigen::Vector2d info_mean = Eigen::Vector2d::Zero();
  for (const auto& e : estimates) {
    if (e.cov.isZero(0.0)) return e;  // an exact estimate dominates every other
    Eigen::LDLT<Eigen::Matrix2d> ldlt(e.cov);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || ldlt.vectorD().minCoeff() <= 0.0)
      return std::nullopt;
    const Eigen::Matrix2d inv = ldlt.solve(Eigen::Matrix2d::Identity());
    info += inv;
    info_mean += inv * e.mean;
  }
  Eigen::LDLT<Eigen::Matrix2d> total(info);
  if (total.info() != Eigen::Success || total.vectorD().minCoeff() <= 0.0) return std::nullopt;
  Gaussian2 out;
  out.cov = total.solve(Eigen::Matrix2d::Identity());
  out.cov = 0.5 * (out.cov + out.cov.transpose());
  out.mean = out.cov * info_mean;
  return out;
}

namespace {
template <int N>
bool is_cov(const Eigen::Matrix<double, N, N>& cov) {
  if (!cov.allFinite()) return false;
  const double scale = std::max(1.0, cov.cwiseAbs().maxCoeff());
  if (!(cov - cov.transpose()).isZero(1e-9 * scale)) return false;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> es(cov, Eigen::EigenvaluesOnly);
  return es.eigenvalues().minCoeff() >= -1e-12 * scale;
}

template <int N>
double mahalanobis2(const Eigen::Matrix<double, N, N>& cov, const Eigen::Matrix<double, N, 1>& r) {
  Eigen::LDLT<Eigen::Matrix<double, N, N>> ldlt(cov);
  if (ldlt.info() != Eigen::Success || ldlt.vectorD().minCoeff() <= 0.0)
    return r.isZero(0.0) ? 0.0 : std::numeric_limits<double>::infinity();
  return r.dot(ldlt.solve(r));
}
}  // namespace

bool is_covariance(const Eigen::Matrix2d& cov) {
  return is_cov<2>(cov);
}
bool is_covariance(const Eigen::Matrix3d& cov) {
  return is_cov<3>(cov);
}

double nees(const Gaussian2& estimate, const Eigen::Vector2d& truth) {
  return mahalanobis2<2>(estimate.cov, truth - estimate.mean);
}

double nees(const PoseGaussian& estimate, const Pose2& truth) {
  const Eigen::Vector3d r{truth.x_mm - estimate.mean.x_mm, truth.y_mm - estimate.mean.y_mm,
                          angle_diff(truth.phi_rad, estimate.mean.phi_rad)};
  return mahalanobis2<3>(estimate.cov, r);
}

}  // namespace swarmloc::geometry
