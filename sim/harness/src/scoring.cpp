#include "swarmloc/harness/scoring.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <set>

#include "swarmloc/accuracy/accuracy.hpp"
#include "swarmloc/geometry/angle.hpp"

namespace swarmloc::harness {

std::vector<sim::EstimateRecord> score_solution(const estimation::Problem& problem,
                                                const estimation::Solution& solution,
                                                const std::map<std::string, geometry::Pose2>& truth,
                                                const std::vector<std::string>& unknown,
                                                const std::string& trial, bool swarm, double t,
                                                const std::string& estimator) {
  std::vector<sim::EstimateRecord> out;
  for (const auto& id : unknown) {
    const auto it = truth.find(id);
    if (it == truth.end()) continue;
    const estimation::UnitEstimate* u = nullptr;
    for (std::size_t i = 0; i < problem.units.size(); ++i)
      if (problem.units[i].id == id &&
          solution.units[i].resolution != estimation::Resolution::unresolved)
        u = &solution.units[i];
    if (!u) continue;
    const geometry::Pose2& p = it->second;
    double nearest = 1e18;
    for (const auto& [other, q] : truth)
      if (other != id) nearest = std::min(nearest, std::hypot(p.x_mm - q.x_mm, p.y_mm - q.y_mm));
    sim::EstimateRecord r;
    r.trial = trial;
    r.group = swarm ? fmt::format("t{:04.0f}", t) : id;
    r.estimator = estimator;
    r.target = id;
    r.t = t;
    r.truth = p.position();
    const auto g = u->pose.position();
    r.estimate = {g.mean.x(), g.mean.y()};
    r.cov = {g.cov(0, 0), g.cov(0, 1), g.cov(1, 0), g.cov(1, 1)};
    r.range_mm = nearest;
    if (u->resolution == estimation::Resolution::full_pose) {
      r.truth_phi = p.phi_rad;
      r.estimate_phi = u->pose.mean.phi_rad;
    }
    out.push_back(std::move(r));
  }
  return out;
}

SwarmScore swarm_score(const std::vector<sim::EstimateRecord>& estimates,
                       std::size_t unknown_units) {
  SwarmScore s;
  std::set<std::string> instants;
  std::vector<double> errors;
  double se = 0;
  std::size_t within = 0;
  for (const auto& e : estimates) {
    instants.insert(e.group);
    errors.push_back(std::hypot(e.estimate.x() - e.truth.x(), e.estimate.y() - e.truth.y()));
    se += std::pow(e.estimate.x() - e.truth.x(), 2) + std::pow(e.estimate.y() - e.truth.y(), 2);
    if (errors.back() <= 0.01 * e.range_mm) ++within;
  }
  s.estimates = estimates.size();
  const std::size_t scored = instants.size() * unknown_units;
  s.estimated_fraction =
      scored ? static_cast<double>(s.estimates) / static_cast<double>(scored) : 0.0;
  if (!errors.empty()) {
    s.position_rmse_mm = std::sqrt(se / static_cast<double>(s.estimates));
    std::nth_element(errors.begin(),
                     errors.begin() + static_cast<std::ptrdiff_t>(errors.size() / 2), errors.end());
    s.median_error_mm = errors[errors.size() / 2];
    s.within_1pct_fraction = static_cast<double>(within) / static_cast<double>(errors.size());
  }
  return s;
}

ErrorStats error_stats(const std::vector<sim::EstimateRecord>& estimates,
                       std::size_t unknown_units) {
  ErrorStats s;
  s.score = swarm_score(estimates, unknown_units);
  if (estimates.empty()) return s;
  std::vector<double> errors;
  double nees = 0;
  std::size_t gross = 0;
  for (const auto& e : estimates) {
    const Eigen::Vector2d d = e.estimate - e.truth;
    errors.push_back(d.norm());
    if (errors.back() > kGrossErrorMm) ++gross;
    Eigen::Matrix2d c;
    c << e.cov[0], e.cov[1], e.cov[2], e.cov[3];
    if (c.allFinite() && c.determinant() > 0 && c(0, 0) > 0) {
      nees += d.dot(c.inverse() * d);
      ++s.nees_samples;
    }
  }
  std::sort(errors.begin(), errors.end());
  s.p95_error_mm = errors[std::min(
      errors.size() - 1, static_cast<std::size_t>(0.95 * static_cast<double>(errors.size())))];
  s.gross_fraction = static_cast<double>(gross) / static_cast<double>(errors.size());
  if (s.nees_samples) {
    const double dof = 2.0 * static_cast<double>(s.nees_samples);
    s.nees_per_dof = nees / dof;
    s.nees_low = accuracy::chi2_quantile(0.025, dof) / dof;
    s.nees_high = accuracy::chi2_quantile(0.975, dof) / dof;
  }
  return s;
}

nlohmann::json error_stats_json(const ErrorStats& s) {
  const auto value = [](const std::optional<double>& v) {
    return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
  };
  return {{"estimates", s.score.estimates},
          {"estimated_fraction", s.score.estimated_fraction},
          {"gross_error_fraction", s.gross_fraction},
          {"position_rmse_mm", value(s.score.position_rmse_mm)},
          {"median_error_mm", value(s.score.median_error_mm)},
          {"p95_error_mm", value(s.p95_error_mm)},
          {"within_1pct_fraction", value(s.score.within_1pct_fraction)}};
}

}  // namespace swarmloc::harness
