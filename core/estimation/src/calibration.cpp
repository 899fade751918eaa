#include "swarmloc/estimation/calibration.hpp"

#include <fmt/format.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

#include "swarmloc/estimation/chi2.hpp"

namespace swarmloc::estimation {

using hal::ErrorKind;

namespace {

struct Linearisation {
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();  // AᵀΣ⁻¹A
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();     // AᵀΣ⁻¹(r − r_g)
  double cost = 0.0;                                 // Q
  bool degenerate_point = false;
  std::size_t bad_index = 0;
};

Linearisation linearise(std::span<const CalibrationPoint> pts, const geometry::Pose2& s) {
  Linearisation L;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto& p = pts[i];
    const double dx = p.landmark_mm.x() - s.x_mm;
    const double dy = p.landmark_mm.y() - s.y_mm;
    const double d2 = dx * dx + dy * dy;
    const double d = std::sqrt(d2);
    if (d < 1e-9) {
      L.degenerate_point = true;
      L.bad_index = i;
      return L;
    }
    // eq. 3.7 (prediction) and eq. 3.9 (Jacobian J_i at s_g).
    const double rho_g = d;
    const double theta_g = std::atan2(dy, dx) - s.phi_rad;
    Eigen::Matrix<double, 2, 3> J;
    J << -dx / d, -dy / d, 0.0,  //
        dy / d2, -dx / d2, -1.0;
    const Eigen::Vector2d e{p.z.rho_mm - rho_g, geometry::angle_diff(p.z.theta_rad, theta_g)};
    const Eigen::Vector2d w{1.0 / (p.z.sigma_rho_mm * p.z.sigma_rho_mm),
                            1.0 / (p.z.sigma_theta_rad * p.z.sigma_theta_rad)};
    L.normal += J.transpose() * w.asDiagonal() * J;
    L.rhs += J.transpose() * w.cwiseProduct(e);
    L.cost += e.dot(w.cwiseProduct(e));
  }
  return L;
}

std::vector<CalibrationResidual> residuals(std::span<const CalibrationPoint> pts,
                                           const geometry::Pose2& s) {
  std::vector<CalibrationResidual> out;
  out.reserve(pts.size());
  for (const auto& p : pts) {
    const auto pred = geometry::world_to_polar(s, p.landmark_mm);
    out.push_back({p.z.rho_mm - pred.rho_mm, geometry::angle_diff(p.z.theta_rad, pred.theta_rad)});
  }
  return out;
}

hal::Error bad_input(std::string what) {
  return hal::make_error(ErrorKind::invalid_argument, std::move(what));
}

hal::Status validate_inputs(std::span<const CalibrationPoint> points,
                            const geometry::Pose2& initial_guess) {
  if (points.size() < 2)
    return bad_input(
        fmt::format("calibration needs at least 2 landmark positions (3 unknowns, 2 "
                    "equations each), got {}",
                    points.size()));
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    if (!p.landmark_mm.allFinite() || !std::isfinite(p.z.rho_mm) || !std::isfinite(p.z.theta_rad))
      return bad_input(fmt::format("points[{}]: non-finite landmark position or measurement", i));
    if (!(p.z.sigma_rho_mm > 0.0) || !std::isfinite(p.z.sigma_rho_mm))
      return bad_input(
          fmt::format("points[{}].sigma_rho: must be > 0, got {}", i, p.z.sigma_rho_mm));
    if (!(p.z.sigma_theta_rad > 0.0) || !std::isfinite(p.z.sigma_theta_rad))
      return bad_input(
          fmt::format("points[{}].sigma_theta: must be > 0, got {}", i, p.z.sigma_theta_rad));
  }
  if (!std::isfinite(initial_guess.x_mm) || !std::isfinite(initial_guess.y_mm) ||
      !std::isfinite(initial_guess.phi_rad))
    return bad_input("initial guess: must be finite");
  return {};
}

hal::Status check_layout(const Linearisation& L, const CalibrationOptions& options) {
  if (L.degenerate_point)
    return bad_input(
        fmt::format("points[{}]: the landmark is at the sensor position; the bearing "
                    "is undefined",
                    L.bad_index));
  // Condition number of the normal matrix scaled to a unit diagonal (mm and rad differ by
  // orders of magnitude, so the raw one says nothing).
  const Eigen::Vector3d d = L.normal.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Eigen::Matrix3d scaled = d.asDiagonal() * L.normal * d.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(scaled, Eigen::EigenvaluesOnly);
  const double lo = es.eigenvalues().minCoeff();
  const double hi = es.eigenvalues().maxCoeff();
  if (!(lo > 0.0) || hi / lo > options.max_condition)
    return bad_input(
        fmt::format("degenerate calibration layout: AᵀΣ⁻¹A is singular (condition {:.3g}); "
                    "place the landmark at positions that are not all on one line "
                    "through the sensor",
                    lo > 0.0 ? hi / lo : INFINITY));
  return {};
}

struct Step {
  Eigen::Vector3d delta;  // the step taken, possibly halved
  geometry::Pose2 trial;  // the pose it leads to
  Linearisation LT;       // the linearisation at trial
};

// One Gauss-Newton step from s.
Step gauss_newton_step(std::span<const CalibrationPoint> points, const geometry::Pose2& s,
                       const Linearisation& L) {
  Eigen::LDLT<Eigen::Matrix3d> ldlt(L.normal);
  Eigen::Vector3d delta = ldlt.solve(L.rhs);  // (AᵀΣ⁻¹A)⁻¹ AᵀΣ⁻¹ (r − r_g), eq. 3.10/3.11
  // Halve a step that raises Q: a guess far off is still pulled in.
  geometry::Pose2 trial;
  Linearisation LT;
  for (int halvings = 0;; ++halvings) {
    trial = {s.x_mm + delta.x(), s.y_mm + delta.y(), geometry::wrap_angle(s.phi_rad + delta.z())};
    LT = linearise(points, trial);
    if ((!LT.degenerate_point && LT.cost <= L.cost * (1.0 + 1e-12) + 1e-12) || halvings >= 30)
      break;
    delta *= 0.5;
  }
  return {delta, trial, LT};
}

CalibrationResult converged_result(std::span<const CalibrationPoint> points,
                                   const geometry::Pose2& s, const Linearisation& L, int it) {
  CalibrationResult r;
  r.pose.mean = s;
  Eigen::LDLT<Eigen::Matrix3d> final_ldlt(L.normal);
  r.pose.cov = final_ldlt.solve(Eigen::Matrix3d::Identity());  // (AᵀΣ⁻¹A)⁻¹
  r.pose.cov = 0.5 * (r.pose.cov + r.pose.cov.transpose());
  r.iterations = it;
  r.cost = L.cost;
  r.residuals = residuals(points, s);
  return r;
}

// A unit mistake that makes honest readings contradict their σ's: the factors that undo it.
struct UnitMistake {
  const char* cause;
  double rho_scale;
  double theta_scale;
};

constexpr double kDegree = geometry::kPi / 180.0;
constexpr UnitMistake kUnitMistakes[] = {
    {"theta looks like degrees, not radians", 1.0, kDegree},
    {"rho looks like metres, not millimetres", 1000.0, 1.0},
    {"rho looks like centimetres, not millimetres", 10.0, 1.0},
    {"theta looks like degrees and rho like metres", 1000.0, kDegree},
};

// The p-value of a refit with a unit mistake undone, σ's kept (a default σ given in the
// right unit) or scaled with their readings (σ in the same wrong unit); the better of the two.
double p_value_undone(std::span<const CalibrationPoint> points, const geometry::Pose2& initial,
                      const CalibrationOptions& options, const UnitMistake& m) {
  double best = 0.0;
  for (const bool scale_sigma : {false, true}) {
    std::vector<CalibrationPoint> fixed(points.begin(), points.end());
    for (auto& p : fixed) {
      p.z.rho_mm *= m.rho_scale;
      p.z.theta_rad = geometry::wrap_angle(p.z.theta_rad * m.theta_scale);
      if (scale_sigma) {
        p.z.sigma_rho_mm *= m.rho_scale;
        p.z.sigma_theta_rad *= m.theta_scale;
      }
    }
    auto r = calibrate_sensor_pose(fixed, initial, options);
    if (!r) continue;
    const auto dof = static_cast<double>(2 * fixed.size()) - 3.0;
    best = std::max(best, chi2_upper_tail(r->cost, dof));
  }
  return best;
}

// No unit mistake explains the data: one point dominating Q (a misread or misplaced
// landmark), or residuals larger than the σ's claim throughout.
std::string other_cause(std::span<const CalibrationPoint> points, const CalibrationResult& r,
                        const CalibrationFit& fit) {
  std::size_t worst = 0;
  double worst_q = -1.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double er = r.residuals[i].rho_mm / points[i].z.sigma_rho_mm;
    const double et = r.residuals[i].theta_rad / points[i].z.sigma_theta_rad;
    if (er * er + et * et > worst_q) worst_q = er * er + et * et, worst = i;
  }
  if (worst_q > 0.5 * fit.cost)
    return fmt::format(
        "points[{}] alone contributes {:.0f} % of Q (residual rho {:.4g} mm, theta {:.4g} rad): "
        "a misread reading or a misplaced landmark?",
        worst, 100.0 * worst_q / fit.cost, r.residuals[worst].rho_mm, r.residuals[worst].theta_rad);
  const double n = static_cast<double>(points.size());
  return fmt::format(
      "the residuals are {:.3g} times the claimed sigma_rho and {:.3g} times the claimed "
      "sigma_theta (rms): the sigma's are too small, or the readings are biased",
      std::sqrt(fit.cost_rho / n), std::sqrt(fit.cost_theta / n));
}

}  // namespace

CalibrationFit test_calibration_fit(std::span<const CalibrationPoint> points,
                                    const geometry::Pose2& initial_guess,
                                    const CalibrationOptions& options,
                                    const CalibrationResult& result, double significance) {
  CalibrationFit fit;
  fit.cost = result.cost;
  fit.dof = static_cast<int>(2 * result.residuals.size()) - 3;
  for (std::size_t i = 0; i < points.size() && i < result.residuals.size(); ++i) {
    const double er = result.residuals[i].rho_mm / points[i].z.sigma_rho_mm;
    const double et = result.residuals[i].theta_rad / points[i].z.sigma_theta_rad;
    fit.cost_rho += er * er;
    fit.cost_theta += et * et;
  }
  fit.p_value = fit.dof > 0 ? chi2_upper_tail(fit.cost, fit.dof) : 1.0;
  fit.consistent = fit.p_value >= significance;
  if (fit.consistent || points.size() != result.residuals.size()) return fit;
  for (const auto& m : kUnitMistakes) {
    const double p = p_value_undone(points, initial_guess, options, m);
    if (p >= significance) {
      fit.likely_cause = fmt::format("{} (undone, the fit is consistent: p = {:.2g})", m.cause, p);
      return fit;
    }
  }
  fit.likely_cause = other_cause(points, result, fit);
  return fit;
}

hal::Result<CalibrationResult> calibrate_sensor_pose(std::span<const CalibrationPoint> points,
                                                     const geometry::Pose2& initial_guess,
                                                     const CalibrationOptions& options) {
  SWARMLOC_TRY(validate_inputs(points, initial_guess));

  geometry::Pose2 s = initial_guess;
  s.phi_rad = geometry::wrap_angle(s.phi_rad);
  Linearisation L = linearise(points, s);
  SWARMLOC_TRY(check_layout(L, options));
  for (int it = 1; it <= options.max_iterations; ++it) {
    const auto [delta, trial, LT] = gauss_newton_step(points, s, L);
    if (LT.degenerate_point) SWARMLOC_TRY(check_layout(LT, options));
    s = trial;
    L = LT;
    if (std::abs(delta.x()) < options.position_tolerance_mm &&
        std::abs(delta.y()) < options.position_tolerance_mm &&
        std::abs(delta.z()) < options.angle_tolerance_rad) {
      SWARMLOC_TRY(check_layout(L, options));
      return converged_result(points, s, L, it);
    }
  }
  return hal::make_error(ErrorKind::timeout,
                         fmt::format("calibration did not converge in {} iterations (last pose "
                                     "{:.3f}, {:.3f}, {:.5f}); check the initial guess and the "
                                     "landmark positions",
                                     options.max_iterations, s.x_mm, s.y_mm, s.phi_rad));
}

}  // namespace swarmloc::estimation
