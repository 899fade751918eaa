#include "swarmloc/estimation/thesis.hpp"

#include <Eigen/Cholesky>
#include <cassert>
#include <cmath>
#include <vector>

namespace swarmloc::estimation {

using geometry::AngleGaussian;
using geometry::Gaussian2;
using geometry::PoseGaussian;

Observation merge_repeated(std::span<const Observation> samples) {
  assert(!samples.empty());
  if (samples.size() == 1) return samples.front();
  double info_rho = 0.0;
  double weighted_rho = 0.0;
  std::vector<AngleGaussian> thetas;
  thetas.reserve(samples.size());
  for (const auto& s : samples) {
    const double w = 1.0 / (s.sigma_rho_mm * s.sigma_rho_mm);
    info_rho += w;
    weighted_rho += w * s.rho_mm;
    thetas.push_back({s.theta_rad, s.sigma_theta_rad * s.sigma_theta_rad});
  }
  // eq. 3.6 with the wrapped error term of §3.4.2.2: the θ mean is taken on the circle.
  const auto theta = geometry::fuse_angles(thetas);
  return {weighted_rho / info_rho, theta.mean_rad, std::sqrt(1.0 / info_rho),
          std::sqrt(theta.var_rad2)};
}

namespace {

// Jacobian of x = s + ρ[cos β, sin β] (β = φ + θ) with respect to (u, v, φ) and to (ρ, θ).
struct PositionJacobian {
  Eigen::Matrix<double, 2, 3> pose;
  Eigen::Matrix2d meas;  // J_g of eq. 4.35
};

PositionJacobian position_jacobian(double rho, double beta) {
  const double c = std::cos(beta);
  const double s = std::sin(beta);
  PositionJacobian j;
  j.pose << 1.0, 0.0, -rho * s,  //
      0.0, 1.0, rho * c;
  j.meas << c, -rho * s,  //
      s, rho * c;
  return j;
}

}  // namespace

Gaussian2 individual_position(const PoseGaussian& sensor, const Observation& z) {
  const double beta = sensor.mean.phi_rad + z.theta_rad;  // eq. 4.20: β = φ + θ
  const auto j = position_jacobian(z.rho_mm, beta);
  const Eigen::Vector2d meas_var{z.sigma_rho_mm * z.sigma_rho_mm,
                                 z.sigma_theta_rad * z.sigma_theta_rad};
  Gaussian2 x;
  x.mean = geometry::polar_to_world(sensor.mean, {z.rho_mm, z.theta_rad});
  // eq. 4.35: J_g diag(σρ², σθ²) J_gᵀ + [I | ∂x/∂φ] Σ_pose [I | ∂x/∂φ]ᵀ; with a diagonal-block
  // Σ_pose the second term is Σ_s + J_g diag(0, σφ²) J_gᵀ, the thesis form.
  x.cov = j.meas * meas_var.asDiagonal() * j.meas.transpose() +
          j.pose * sensor.cov * j.pose.transpose();
  x.cov = 0.5 * (x.cov + x.cov.transpose());
  return x;
}

std::optional<Gaussian2> collaborative_position(std::span<const Gaussian2> individual) {
  return geometry::fuse_gaussians(individual);  // eq. 4.41
}

MergedRange merge_ranges(double rho_a, double sigma_a, double rho_b, double sigma_b) {
  const double va = sigma_a * sigma_a;
  const double vb = sigma_b * sigma_b;
  // eq. 4.47, written as σ_b²ρ_a + σ_a²ρ_b over σ_a² + σ_b² (stable for very unequal σ).
  return {(vb * rho_a + va * rho_b) / (va + vb), va * vb / (va + vb)};
}

PoseGaussian inter_calibrate(const PoseGaussian& known, const Observation& k_to_c,
                             const Observation& c_to_k) {
  const auto rho = merge_ranges(k_to_c.rho_mm, k_to_c.sigma_rho_mm, c_to_k.rho_mm,
                                c_to_k.sigma_rho_mm);  // eq. 4.47
  const double beta = known.mean.phi_rad + k_to_c.theta_rad;
  const auto pos =
      geometry::polar_to_world(known.mean, {rho.rho_mm, k_to_c.theta_rad});  // eq. 4.48
  PoseGaussian out;
  out.mean = {pos.x(), pos.y(),
              geometry::wrap_angle(geometry::kPi + known.mean.phi_rad + k_to_c.theta_rad -
                                   c_to_k.theta_rad)};  // eq. 4.52
  // First-order propagation over w = (u, v, φ_K, ρ{K,C}, θ<K,C>, θ<C,K>), independent blocks.
  const auto j = position_jacobian(rho.rho_mm, beta);
  Eigen::Matrix<double, 3, 6> J = Eigen::Matrix<double, 3, 6>::Zero();
  J.block<2, 3>(0, 0) = j.pose;
  J.block<2, 2>(0, 3) = j.meas;
  J.block<1, 3>(2, 0) << 0.0, 0.0, 1.0;
  J(2, 4) = 1.0;
  J(2, 5) = -1.0;
  Eigen::Matrix<double, 6, 6> W = Eigen::Matrix<double, 6, 6>::Zero();
  W.block<3, 3>(0, 0) = known.cov;
  W(3, 3) = rho.var_mm2;
  W(4, 4) = k_to_c.sigma_theta_rad * k_to_c.sigma_theta_rad;
  W(5, 5) = c_to_k.sigma_theta_rad * c_to_k.sigma_theta_rad;
  // Position block = eq. 4.48, φ variance = σθ<K,C>² + σφK² + σθ<C,K>² (eq. 4.52).
  out.cov = J * W * J.transpose();
  out.cov = 0.5 * (out.cov + out.cov.transpose());
  return out;
}

std::optional<CollaborativePose> collaborative_pose(std::span<const PairwiseLink> links) {
  if (links.empty()) return std::nullopt;
  struct Part {
    PoseGaussian g;
    bool has_phi;
  };
  std::vector<Part> parts;
  parts.reserve(links.size());
  for (const auto& l : links) {
    if (l.c_to_k) {
      parts.push_back({inter_calibrate(l.known, l.k_to_c, *l.c_to_k), true});  // eq. 4.54 terms
    } else {
      // No reverse measurement: the position from K alone (eq. 4.35), no φ information.
      const auto x = individual_position(l.known, l.k_to_c);
      PoseGaussian g;
      g.mean = {x.mean.x(), x.mean.y(), 0.0};
      g.cov.topLeftCorner<2, 2>() = x.cov;
      parts.push_back({g, false});
    }
  }
  // eq. 4.54: Σ = (Σ Σᵢ⁻¹)⁻¹, s = Σ Σ Σᵢ⁻¹ sᵢ.
  Eigen::Matrix2d info = Eigen::Matrix2d::Zero();
  std::vector<Eigen::Matrix2d> inv(parts.size());
  for (std::size_t i = 0; i < parts.size(); ++i) {
    Eigen::LDLT<Eigen::Matrix2d> ldlt(parts[i].g.cov.topLeftCorner<2, 2>());
    if (ldlt.info() != Eigen::Success || ldlt.vectorD().minCoeff() <= 0.0) return std::nullopt;
    inv[i] = ldlt.solve(Eigen::Matrix2d::Identity());
    info += inv[i];
  }
  Eigen::LDLT<Eigen::Matrix2d> total(info);
  if (total.info() != Eigen::Success || total.vectorD().minCoeff() <= 0.0) return std::nullopt;
  const Eigen::Matrix2d pos_cov = total.solve(Eigen::Matrix2d::Identity());
  Eigen::Vector2d pos = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < parts.size(); ++i)
    pos += pos_cov * inv[i] * parts[i].g.mean.position();

  CollaborativePose out;
  out.pose.mean.x_mm = pos.x();
  out.pose.mean.y_mm = pos.y();
  out.pose.cov.topLeftCorner<2, 2>() = 0.5 * (pos_cov + pos_cov.transpose());

  // eq. 4.56 on the circle: σ² = 1/Σ(1/σᵢ²), φ = Σ(φᵢ/σᵢ²)·σ² with wrapped residuals.
  std::vector<AngleGaussian> phis;
  for (const auto& p : parts)
    if (p.has_phi) phis.push_back({p.g.mean.phi_rad, p.g.cov(2, 2)});
  if (phis.empty()) return out;  // orientation unobservable: nothing measured from C
  const auto phi = geometry::fuse_angles(phis);
  out.orientation_observed = true;
  out.pose.mean.phi_rad = phi.mean_rad;
  out.pose.cov(2, 2) = phi.var_rad2;
  // cov(s, φ) = Σᵢ Aᵢ cov(sᵢ, φᵢ) bᵢ with Aᵢ = Σ Σᵢ⁻¹ and bᵢ = σ²/σᵢ² (links independent).
  Eigen::Vector2d cross = Eigen::Vector2d::Zero();
  if (phi.var_rad2 > 0.0) {
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (!parts[i].has_phi) continue;
      const double b = parts[i].g.cov(2, 2) > 0.0 ? phi.var_rad2 / parts[i].g.cov(2, 2) : 0.0;
      cross += pos_cov * inv[i] * parts[i].g.cov.block<2, 1>(0, 2) * b;
    }
  }
  out.pose.cov.block<2, 1>(0, 2) = cross;
  out.pose.cov.block<1, 2>(2, 0) = cross.transpose();
  return out;
}

}  // namespace swarmloc::estimation
