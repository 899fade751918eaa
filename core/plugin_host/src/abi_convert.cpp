#include "swarmloc/plugin_host/abi_convert.hpp"

#include <fmt/format.h>
#include <cmath>

#include "swarmloc/estimation/validate.hpp"

namespace swarmloc::plugin_host {

using estimation::Resolution;

AbiProblem::AbiProblem(const estimation::Problem& p) {
  units_.reserve(p.units.size());
  for (const auto& u : p.units) {
    swl_unit cu{};
    cu.id = u.id.c_str();
    cu.known = u.pose ? 1 : 0;
    if (u.pose) {
      cu.pose[0] = u.pose->mean.x_mm;
      cu.pose[1] = u.pose->mean.y_mm;
      cu.pose[2] = u.pose->mean.phi_rad;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) cu.cov[3 * r + c] = u.pose->cov(r, c);
    }
    units_.push_back(cu);
  }
  landmarks_.reserve(p.landmarks.size());
  for (const auto& l : p.landmarks) landmarks_.push_back({l.id.c_str()});
  measurements_.reserve(p.measurements.size());
  for (const auto& m : p.measurements)
    measurements_.push_back(
        {m.from, m.to, m.rho_mm, m.theta_rad, m.sigma_rho_mm, m.sigma_theta_rad, m.t_s});
  problem_.unit_count = static_cast<std::uint32_t>(units_.size());
  problem_.units = units_.data();
  problem_.landmark_count = static_cast<std::uint32_t>(landmarks_.size());
  problem_.landmarks = landmarks_.data();
  problem_.measurement_count = static_cast<std::uint32_t>(measurements_.size());
  problem_.measurements = measurements_.data();
  problem_.t = p.t_s;
}

AbiSolution::AbiSolution(std::size_t unit_count, std::size_t landmark_count)
    : units_(unit_count), landmarks_(landmark_count) {
  solution_.units = units_.data();
  solution_.landmarks = landmarks_.data();
}

namespace {
bool finite(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}
}  // namespace

hal::Result<estimation::Solution> AbiSolution::to_solution(std::string_view plugin) const {
  estimation::Solution s;
  s.units.resize(units_.size());
  s.landmarks.resize(landmarks_.size());
  auto broken = [&](std::string what) {
    return hal::make_error(hal::ErrorKind::protocol,
                           fmt::format("estimator plugin {} returned {}", plugin, what));
  };
  for (std::size_t i = 0; i < units_.size(); ++i) {
    const auto& cu = units_[i];
    auto& e = s.units[i];
    if (cu.resolution == SWL_UNRESOLVED) continue;
    if (cu.resolution != SWL_POSITION_ONLY && cu.resolution != SWL_FULL_POSE)
      return broken(fmt::format("resolution code {} for unit {}", cu.resolution, i));
    if (!finite(cu.pose, 3) || !finite(cu.cov, 9)) {
      e.non_finite = true;  // this unit only: one bad reading must not blank the whole swarm
      continue;
    }
    e.resolution = static_cast<Resolution>(cu.resolution);
    e.pose.mean = {cu.pose[0], cu.pose[1], geometry::wrap_angle(cu.pose[2])};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) e.pose.cov(r, c) = cu.cov[3 * r + c];
    if (e.resolution == Resolution::position_only) {
      e.pose.mean.phi_rad = 0.0;
      e.pose.cov.row(2).setZero();
      e.pose.cov.col(2).setZero();
    }
  }
  for (std::size_t i = 0; i < landmarks_.size(); ++i) {
    const auto& cl = landmarks_[i];
    auto& e = s.landmarks[i];
    if (cl.resolution == SWL_UNRESOLVED) continue;
    if (cl.resolution != SWL_POSITION_ONLY)
      return broken(fmt::format("resolution code {} for landmark {}", cl.resolution, i));
    if (!finite(cl.position, 2) || !finite(cl.cov, 4)) {
      e.non_finite = true;
      continue;
    }
    e.resolution = Resolution::position_only;
    e.position.mean = {cl.position[0], cl.position[1]};
    e.position.cov << cl.cov[0], cl.cov[1], cl.cov[2], cl.cov[3];
  }
  return s;
}

hal::Result<estimation::Problem> problem_from_abi(const swl_problem& cp) {
  auto bad = [](std::string what) {
    return hal::make_error(hal::ErrorKind::invalid_argument, std::move(what));
  };
  if ((cp.unit_count > 0 && !cp.units) || (cp.landmark_count > 0 && !cp.landmarks) ||
      (cp.measurement_count > 0 && !cp.measurements))
    return bad("problem: a non-empty array is NULL");
  estimation::Problem p;
  p.t_s = cp.t;
  p.units.reserve(cp.unit_count);
  for (std::uint32_t i = 0; i < cp.unit_count; ++i) {
    const auto& cu = cp.units[i];
    if (!cu.id) return bad(fmt::format("units[{}].id: NULL", i));
    estimation::UnitSpec u{cu.id, std::nullopt};
    if (cu.known) {
      geometry::PoseGaussian g;
      g.mean = {cu.pose[0], cu.pose[1], geometry::wrap_angle(cu.pose[2])};
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) g.cov(r, c) = cu.cov[3 * r + c];
      u.pose = g;
    }
    p.units.push_back(std::move(u));
  }
  p.landmarks.reserve(cp.landmark_count);
  for (std::uint32_t i = 0; i < cp.landmark_count; ++i) {
    if (!cp.landmarks[i].id) return bad(fmt::format("landmarks[{}].id: NULL", i));
    p.landmarks.push_back({cp.landmarks[i].id});
  }
  p.measurements.reserve(cp.measurement_count);
  for (std::uint32_t i = 0; i < cp.measurement_count; ++i) {
    const auto& m = cp.measurements[i];
    p.measurements.push_back(
        {m.from, m.to, m.rho, geometry::wrap_angle(m.theta), m.sigma_rho, m.sigma_theta, m.t});
  }
  SWARMLOC_TRY(estimation::validate(p));
  return p;
}

void solution_to_abi(const estimation::Solution& s, const swl_problem& problem, swl_solution& out) {
  for (std::uint32_t i = 0; i < problem.unit_count; ++i) {
    auto& cu = out.units[i];
    cu = swl_unit_estimate{};
    if (i >= s.units.size()) continue;
    const auto& e = s.units[i];
    cu.resolution = static_cast<std::int32_t>(e.resolution);
    if (e.resolution == Resolution::unresolved) continue;
    cu.pose[0] = e.pose.mean.x_mm;
    cu.pose[1] = e.pose.mean.y_mm;
    cu.pose[2] = e.resolution == Resolution::full_pose ? e.pose.mean.phi_rad : 0.0;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        cu.cov[3 * r + c] =
            (e.resolution == Resolution::full_pose || (r < 2 && c < 2)) ? e.pose.cov(r, c) : 0.0;
  }
  for (std::uint32_t i = 0; i < problem.landmark_count; ++i) {
    auto& cl = out.landmarks[i];
    cl = swl_landmark_estimate{};
    if (i >= s.landmarks.size()) continue;
    const auto& e = s.landmarks[i];
    if (e.resolution == Resolution::unresolved) continue;
    cl.resolution = SWL_POSITION_ONLY;
    cl.position[0] = e.position.mean.x();
    cl.position[1] = e.position.mean.y();
    cl.cov[0] = e.position.cov(0, 0);
    cl.cov[1] = e.position.cov(0, 1);
    cl.cov[2] = e.position.cov(1, 0);
    cl.cov[3] = e.position.cov(1, 1);
  }
}

}  // namespace swarmloc::plugin_host
