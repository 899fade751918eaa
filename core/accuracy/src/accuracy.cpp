#include "swarmloc/accuracy/accuracy.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <unordered_map>

#include "swarmloc/estimation/chi2.hpp"
#include "swarmloc/geometry/angle.hpp"

namespace swarmloc::accuracy {
namespace {

using estimation::Problem;
using estimation::Resolution;
using hal::ErrorKind;
using hal::make_error;

hal::Error bad(std::string message) {
  return make_error(ErrorKind::invalid_argument, std::move(message));
}

hal::Result<double> number_at(const nlohmann::json& obj, const char* key,
                              const std::string& where) {
  if (!obj.is_object() || !obj.contains(key)) return bad(where + "." + key + ": missing");
  const nlohmann::json& v = obj.at(key);
  if (!v.is_number()) return bad(where + "." + key + ": expected a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) return bad(where + "." + key + ": not finite");
  return d;
}

// A zero variance beside non-zero ones means "exact in that direction"; the same tiny floor
// as the joint plugin keeps the prior invertible (1 µm², 1 µrad²).
Eigen::Matrix3d floored(const Eigen::Matrix3d& cov) {
  return cov + Eigen::Vector3d(1e-6, 1e-6, 1e-12).asDiagonal().toDenseMatrix();
}

struct Observability {
  std::vector<bool> position;  // per node
  std::vector<bool> heading;   // per unit
};

// The estimators' chain of reasoning (thesis Fig. 3.1) on the topology alone.
Observability observability(const Problem& p) {
  const std::size_t n = p.node_count();
  Observability o{std::vector<bool>(n, false), std::vector<bool>(p.units.size(), false)};
  for (std::size_t i = 0; i < p.units.size(); ++i) {
    if (p.units[i].pose) o.position[i] = o.heading[i] = true;
  }
  bool changed = true;
  while (changed) {
    changed = false;
    for (const auto& m : p.measurements) {
      if (o.position[m.from] && o.heading[m.from] && !o.position[m.to]) {
        o.position[m.to] = true;
        changed = true;
      }
    }
    for (std::size_t u = 0; u < p.units.size(); ++u) {
      if (o.heading[u]) continue;
      std::vector<std::uint32_t> seen;
      for (const auto& m : p.measurements) {
        if (m.from == u && o.position[m.to] &&
            std::find(seen.begin(), seen.end(), m.to) == seen.end()) {
          seen.push_back(m.to);
        }
      }
      if (seen.empty() || (!o.position[u] && seen.size() < 2)) continue;
      o.position[u] = o.heading[u] = true;
      changed = true;
    }
  }
  return o;
}

Eigen::Vector2d node_position(const Truth& t, const Problem& p, std::uint32_t node) {
  if (p.is_landmark(node)) return t.landmarks[node - p.units.size()];
  return t.units[node].position();
}

}  // namespace

double chi2_quantile(double probability, double dof) {
  if (!(dof > 0.0) || !(probability > 0.0) || !(probability < 1.0)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  double lo = 0.0;
  double hi = dof + 40.0 * std::sqrt(2.0 * dof) + 100.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (estimation::gamma_p(0.5 * dof, 0.5 * mid) < probability ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

hal::Result<Truth> truth_from_json(const nlohmann::json& j, const Problem& problem) {
  if (!j.is_object()) return bad("truth: expected a JSON object");
  for (const auto& [key, value] : j.items()) {
    if (key != "units" && key != "landmarks") {
      return bad("truth." + key + ": unknown key (known: units, landmarks)");
    }
    if (!value.is_array()) return bad("truth." + key + ": expected an array");
  }
  std::unordered_map<std::string, std::size_t> unit_index;
  std::unordered_map<std::string, std::size_t> landmark_index;
  for (std::size_t i = 0; i < problem.units.size(); ++i) unit_index[problem.units[i].id] = i;
  for (std::size_t i = 0; i < problem.landmarks.size(); ++i) {
    landmark_index[problem.landmarks[i].id] = i;
  }
  Truth t;
  t.units.resize(problem.units.size());
  t.landmarks.resize(problem.landmarks.size());
  std::vector<bool> have_unit(problem.units.size(), false);
  std::vector<bool> have_landmark(problem.landmarks.size(), false);
  if (j.contains("units")) {
    const auto& units = j.at("units");
    for (std::size_t k = 0; k < units.size(); ++k) {
      const std::string where = "truth.units[" + std::to_string(k) + "]";
      const auto& e = units[k];
      if (!e.is_object() || !e.contains("id") || !e.at("id").is_string()) {
        return bad(where + ".id: missing or not a string");
      }
      const auto it = unit_index.find(e.at("id").get<std::string>());
      if (it == unit_index.end()) {
        return bad(where + ".id: no unit '" + e.at("id").get<std::string>() + "' in the problem");
      }
      if (have_unit[it->second]) return bad(where + ".id: duplicate '" + it->first + "'");
      if (!e.contains("pose")) return bad(where + ".pose: missing");
      SWARMLOC_TRY_ASSIGN(const double x, number_at(e.at("pose"), "x", where + ".pose"));
      SWARMLOC_TRY_ASSIGN(const double y, number_at(e.at("pose"), "y", where + ".pose"));
      SWARMLOC_TRY_ASSIGN(const double phi, number_at(e.at("pose"), "phi", where + ".pose"));
      t.units[it->second] = {x, y, geometry::wrap_angle(phi)};
      have_unit[it->second] = true;
    }
  }
  if (j.contains("landmarks")) {
    const auto& landmarks = j.at("landmarks");
    for (std::size_t k = 0; k < landmarks.size(); ++k) {
      const std::string where = "truth.landmarks[" + std::to_string(k) + "]";
      const auto& e = landmarks[k];
      if (!e.is_object() || !e.contains("id") || !e.at("id").is_string()) {
        return bad(where + ".id: missing or not a string");
      }
      const auto it = landmark_index.find(e.at("id").get<std::string>());
      if (it == landmark_index.end()) {
        return bad(where + ".id: no landmark '" + e.at("id").get<std::string>() +
                   "' in the problem");
      }
      if (have_landmark[it->second]) return bad(where + ".id: duplicate '" + it->first + "'");
      if (!e.contains("position")) return bad(where + ".position: missing");
      SWARMLOC_TRY_ASSIGN(const double x, number_at(e.at("position"), "x", where + ".position"));
      SWARMLOC_TRY_ASSIGN(const double y, number_at(e.at("position"), "y", where + ".position"));
      t.landmarks[it->second] = {x, y};
      have_landmark[it->second] = true;
    }
  }
  for (std::size_t i = 0; i < problem.units.size(); ++i) {
    if (have_unit[i]) continue;
    if (!problem.units[i].pose)
      return bad("truth.units: no entry for unit '" + problem.units[i].id + "'");
    t.units[i] = problem.units[i].pose->mean;
  }
  for (std::size_t i = 0; i < problem.landmarks.size(); ++i) {
    if (!have_landmark[i]) {
      return bad("truth.landmarks: no entry for landmark '" + problem.landmarks[i].id + "'");
    }
  }
  return t;
}

hal::Result<Truth> parse_truth(std::string_view text, const Problem& problem) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return bad("truth: not valid JSON");
  return truth_from_json(j, problem);
}

nlohmann::json truth_to_json(const Truth& truth, const Problem& problem) {
  nlohmann::json units = nlohmann::json::array();
  for (std::size_t i = 0; i < problem.units.size(); ++i) {
    const auto& p = truth.units[i];
    units.push_back({{"id", problem.units[i].id},
                     {"pose", {{"x", p.x_mm}, {"y", p.y_mm}, {"phi", p.phi_rad}}}});
  }
  nlohmann::json landmarks = nlohmann::json::array();
  for (std::size_t i = 0; i < problem.landmarks.size(); ++i) {
    landmarks.push_back(
        {{"id", problem.landmarks[i].id},
         {"position", {{"x", truth.landmarks[i].x()}, {"y", truth.landmarks[i].y()}}}});
  }
  return {{"units", units}, {"landmarks", landmarks}};
}

namespace {

// The bound's state: x, y of every resolved node that is not exact, and φ of each such unit
// with a heading; -1 where a node has no such variable.
struct StateIndex {
  std::vector<int> pos_var, phi_var;
  int n = 0;

  StateIndex(const Problem& p, const Observability& o)
      : pos_var(p.node_count(), -1), phi_var(p.units.size(), -1) {
    for (std::size_t i = 0; i < p.node_count(); ++i) {
      const bool unit = i < p.units.size();
      const bool exact = unit && p.units[i].pose && p.units[i].pose->cov.isZero(0.0);
      if (!o.position[i] || exact) continue;
      pos_var[i] = n;
      n += 2;
      if (unit && o.heading[i]) phi_var[i] = n++;
    }
  }
  [[nodiscard]] int y_var(std::size_t node) const {
    return pos_var[node] < 0 ? -1 : pos_var[node] + 1;
  }
};

// Fisher information of the measurements at the truth, plus the known units' priors.
hal::Result<Eigen::MatrixXd> fisher_information(const Problem& p, const Truth& truth,
                                                const Observability& o, const StateIndex& s) {
  Eigen::MatrixXd f = Eigen::MatrixXd::Zero(s.n, s.n);
  for (const auto& m : p.measurements) {
    if (!(o.position[m.from] && o.heading[m.from] && o.position[m.to])) continue;
    const Eigen::Vector2d d = node_position(truth, p, m.to) - truth.units[m.from].position();
    const double q = d.squaredNorm();
    if (q <= 0.0)
      return bad("truth: " + p.units[m.from].id + " and " + p.node_id(m.to) +
                 " are at the same point");
    const double r = std::sqrt(q);
    // ∂(ρ, θ)/∂(xᵢ, yᵢ, φᵢ, xⱼ, yⱼ) at the truth.
    Eigen::Matrix<double, 2, 5> j;
    j << -d.x() / r, -d.y() / r, 0.0, d.x() / r, d.y() / r,  //
        d.y() / q, -d.x() / q, -1.0, -d.y() / q, d.x() / q;
    const std::array<int, 5> var = {s.pos_var[m.from], s.y_var(m.from), s.phi_var[m.from],
                                    s.pos_var[m.to], s.y_var(m.to)};
    const Eigen::Vector2d w(1.0 / (m.sigma_rho_mm * m.sigma_rho_mm),
                            1.0 / (m.sigma_theta_rad * m.sigma_theta_rad));
    for (int a = 0; a < 5; ++a) {
      if (var[static_cast<std::size_t>(a)] < 0) continue;
      for (int b = 0; b < 5; ++b) {
        if (var[static_cast<std::size_t>(b)] < 0) continue;
        f(var[static_cast<std::size_t>(a)], var[static_cast<std::size_t>(b)]) +=
            w(0) * j(0, a) * j(0, b) + w(1) * j(1, a) * j(1, b);
      }
    }
  }
  for (std::size_t i = 0; i < p.units.size(); ++i) {
    if (!p.units[i].pose || s.pos_var[i] < 0) continue;
    const Eigen::Matrix3d info = floored(p.units[i].pose->cov).inverse();
    const std::array<int, 3> var = {s.pos_var[i], s.pos_var[i] + 1, s.phi_var[i]};
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b)
        f(var[static_cast<std::size_t>(a)], var[static_cast<std::size_t>(b)]) += info(a, b);
    }
  }
  return f;
}

// F⁻¹, or an error when F is singular.
hal::Result<Eigen::MatrixXd> inverse_of(const Eigen::MatrixXd& f) {
  const auto n = f.rows();
  if (n == 0) return Eigen::MatrixXd();
  Eigen::LLT<Eigen::MatrixXd> llt(f);
  // Relative pivot check: a rank-deficient F can still pass LLT by round-off.
  const double scale = f.diagonal().maxCoeff();
  bool singular = llt.info() != Eigen::Success;
  if (!singular) {
    const Eigen::MatrixXd l = llt.matrixL();
    for (Eigen::Index k = 0; k < n; ++k) {
      if (l(k, k) * l(k, k) < 1e-13 * scale) singular = true;
    }
  }
  if (singular) {
    return bad(
        "Fisher information is singular: the measurement geometry does not determine "
        "every resolved node (collinear or coincident nodes?)");
  }
  return Eigen::MatrixXd(llt.solve(Eigen::MatrixXd::Identity(n, n)));
}

}  // namespace

hal::Result<Bound> cramer_rao_bound(const Problem& p, const Truth& truth) {
  if (truth.units.size() != p.units.size() || truth.landmarks.size() != p.landmarks.size()) {
    return bad("truth does not match the problem's units and landmarks");
  }
  if (std::none_of(p.units.begin(), p.units.end(),
                   [](const auto& u) { return u.pose.has_value(); })) {
    return bad(
        "problem: no known unit; the bound needs an anchor (an anchor-free network "
        "has no absolute error)");
  }
  const Observability o = observability(p);
  const StateIndex s(p, o);
  SWARMLOC_TRY_ASSIGN(Eigen::MatrixXd f, fisher_information(p, truth, o, s));
  SWARMLOC_TRY_ASSIGN(const Eigen::MatrixXd crlb, inverse_of(f));
  Bound bound;
  bound.units.resize(p.units.size());
  bound.landmarks.resize(p.landmarks.size());
  for (std::size_t i = 0; i < p.node_count(); ++i) {
    const bool unit = i < p.units.size();
    NodeBound& b = unit ? bound.units[i] : bound.landmarks[i - p.units.size()];
    if (!o.position[i]) continue;
    b.resolution = unit && o.heading[i] ? Resolution::full_pose : Resolution::position_only;
    if (s.pos_var[i] < 0) continue;  // exact anchor: zero bound
    b.is_state = true;
    const std::array<int, 3> var = {s.pos_var[i], s.pos_var[i] + 1, unit ? s.phi_var[i] : -1};
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        const int vr = var[static_cast<std::size_t>(r)];
        const int vc = var[static_cast<std::size_t>(c)];
        if (vr >= 0 && vc >= 0) b.cov(r, c) = crlb(vr, vc);
      }
    }
  }
  bound.fisher = std::move(f);
  return bound;
}

Problem sample_problem(const Problem& topology, const Truth& truth, std::mt19937_64& rng,
                       const OutlierModel& outliers) {
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  Problem p = topology;
  for (std::size_t i = 0; i < p.units.size(); ++i) {
    auto& pose = p.units[i].pose;
    if (!pose) continue;
    pose->mean = truth.units[i];
    if (pose->cov.isZero(0.0)) continue;
    // Σ^½ by eigen-decomposition, so a semi-definite prior (say, heading only) samples too.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(pose->cov);
    const Eigen::Vector3d sd = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
    const Eigen::Vector3d z(n01(rng), n01(rng), n01(rng));
    const Eigen::Vector3d delta = eig.eigenvectors() * sd.cwiseProduct(z);
    pose->mean = geometry::Pose2::from_vector(truth.units[i].vector() + delta);
  }
  for (auto& m : p.measurements) {
    const geometry::Pose2& from = truth.units[m.from];
    const Eigen::Vector2d d = node_position(truth, topology, m.to) - from.position();
    m.rho_mm = d.norm() + m.sigma_rho_mm * n01(rng);
    m.theta_rad = geometry::wrap_angle(std::atan2(d.y(), d.x()) - from.phi_rad +
                                       m.sigma_theta_rad * n01(rng));
    if (outliers.fraction > 0.0 && u01(rng) < outliers.fraction) {
      if (u01(rng) < 0.5) {
        m.rho_mm +=
            outliers.missed_min_mm + (outliers.missed_max_mm - outliers.missed_min_mm) * u01(rng);
      } else {
        m.rho_mm = outliers.weak_return_rho_mm;
      }
    }
    m.rho_mm = std::max(m.rho_mm, 0.0);
  }
  return p;
}

namespace {

// One bounded node's errors over the trials.
struct NodeAcc {
  std::size_t node = 0;
  bool landmark = false;
  const NodeBound* bound = nullptr;
  int resolved = 0;
  double sq_pos = 0.0;
  double sq_phi = 0.0;
  double claimed = 0.0;
  double nees = 0.0;
  int nees_count = 0;
  int nees_invalid = 0;
};

// Adds one trial's estimate of a's node when the estimator resolved it as far as the bound;
// returns its NEES and degrees of freedom when its claimed covariance is positive definite.
std::optional<std::pair<double, int>> accumulate(NodeAcc& a, const estimation::Solution& solution,
                                                 const Truth& truth) {
  const bool full = a.bound->resolution == Resolution::full_pose;
  Eigen::Vector3d err = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  if (a.landmark) {
    if (a.node >= solution.landmarks.size()) return std::nullopt;
    const auto& e = solution.landmarks[a.node];
    if (e.resolution == Resolution::unresolved) return std::nullopt;
    err.head<2>() = e.position.mean - truth.landmarks[a.node];
    cov.topLeftCorner<2, 2>() = e.position.cov;
  } else {
    if (a.node >= solution.units.size()) return std::nullopt;
    const auto& e = solution.units[a.node];
    if (e.resolution == Resolution::unresolved) return std::nullopt;
    if (full && e.resolution != Resolution::full_pose) return std::nullopt;
    const auto& tp = truth.units[a.node];
    err = Eigen::Vector3d(e.pose.mean.x_mm - tp.x_mm, e.pose.mean.y_mm - tp.y_mm,
                          full ? geometry::angle_diff(e.pose.mean.phi_rad, tp.phi_rad) : 0.0);
    cov = e.pose.cov;
  }
  ++a.resolved;
  a.sq_pos += err.head<2>().squaredNorm();
  a.sq_phi += err.z() * err.z();
  a.claimed += std::sqrt(std::max(0.0, cov(0, 0) + cov(1, 1)));
  const int dof = full ? 3 : 2;
  const Eigen::MatrixXd c = cov.topLeftCorner(dof, dof);
  Eigen::LLT<Eigen::MatrixXd> llt(c);
  if (llt.info() != Eigen::Success || !(c.diagonal().array() > 0.0).all()) {
    ++a.nees_invalid;
    return std::nullopt;
  }
  const Eigen::VectorXd e = err.head(dof);
  const double nees = e.dot(llt.solve(e));
  a.nees += nees;
  ++a.nees_count;
  return std::pair{nees, dof};
}

NodeStats node_stats(const NodeAcc& a, const Problem& topology) {
  NodeStats s;
  s.id = a.landmark ? topology.landmarks[a.node].id : topology.units[a.node].id;
  s.is_landmark = a.landmark;
  s.resolution = a.bound->resolution;
  s.trials_resolved = a.resolved;
  s.crlb_position_mm = std::sqrt(a.bound->cov(0, 0) + a.bound->cov(1, 1));
  s.nees_dof = s.resolution == Resolution::full_pose ? 3 : 2;
  s.nees_invalid = a.nees_invalid;
  if (a.resolved > 0) {
    s.rmse_position_mm = std::sqrt(a.sq_pos / a.resolved);
    s.ratio_position = s.rmse_position_mm / s.crlb_position_mm;
    s.claimed_position_mm = a.claimed / a.resolved;
    if (s.resolution == Resolution::full_pose) {
      s.rmse_phi_rad = std::sqrt(a.sq_phi / a.resolved);
      s.crlb_phi_rad = std::sqrt(a.bound->cov(2, 2));
      s.ratio_phi = s.rmse_phi_rad / s.crlb_phi_rad;
    }
  }
  if (a.nees_count > 0) {
    const double k = static_cast<double>(a.nees_count);
    s.nees_mean = a.nees / k;
    s.nees_low = chi2_quantile(0.025, k * s.nees_dof) / k;
    s.nees_high = chi2_quantile(0.975, k * s.nees_dof) / k;
  }
  return s;
}

// The per-node statistics and the pooled ones over all nodes into `report`.
void summarise(const std::vector<NodeAcc>& acc, const Problem& topology, Report& report) {
  double sum_mse = 0.0;
  double sum_trace = 0.0;
  double sum_nees = 0.0;
  double sum_dof = 0.0;
  for (const NodeAcc& a : acc) {
    NodeStats s = node_stats(a, topology);
    if (a.resolved > 0) {
      sum_mse += a.sq_pos / a.resolved;
      sum_trace += a.bound->cov(0, 0) + a.bound->cov(1, 1);
    }
    if (a.nees_count > 0) {
      if (s.nees_mean >= s.nees_low && s.nees_mean <= s.nees_high) ++report.nodes_nees_in_band;
      sum_nees += a.nees;
      sum_dof += static_cast<double>(a.nees_count) * s.nees_dof;
    }
    report.nodes.push_back(std::move(s));
  }
  if (!report.nodes.empty() && sum_trace > 0.0) {
    const double count = static_cast<double>(report.nodes.size());
    report.rmse_position_mm = std::sqrt(sum_mse / count);
    report.crlb_position_mm = std::sqrt(sum_trace / count);
    report.ratio_position = std::sqrt(sum_mse / sum_trace);
  }
  if (sum_dof > 0.0) {
    report.nees_per_dof = sum_nees / sum_dof;
    report.nees_per_dof_low = chi2_quantile(0.025, sum_dof) / sum_dof;
    report.nees_per_dof_high = chi2_quantile(0.975, sum_dof) / sum_dof;
  }
}

// The 95 % interval of the mean per-trial NEES/dof from the trial-to-trial spread.
void nees_interval(const std::vector<double>& trial_nees_per_dof, Report& report) {
  if (trial_nees_per_dof.size() <= 1) return;
  const double k = static_cast<double>(trial_nees_per_dof.size());
  double mean = 0.0;
  for (double v : trial_nees_per_dof) mean += v / k;
  double var = 0.0;
  for (double v : trial_nees_per_dof) var += (v - mean) * (v - mean) / (k - 1.0);
  const double half = 1.959964 * std::sqrt(var / k);
  report.nees_per_dof_ci_low = mean - half;
  report.nees_per_dof_ci_high = mean + half;
}

}  // namespace

hal::Result<Report> run_monte_carlo(const Problem& topology, const Truth& truth,
                                    const SolveFn& solve, const MonteCarloOptions& options) {
  if (options.trials < 1) return bad("trials: must be >= 1");
  SWARMLOC_TRY_ASSIGN(const Bound bound, cramer_rao_bound(topology, truth));
  std::vector<NodeAcc> acc;
  for (std::size_t i = 0; i < topology.units.size(); ++i) {
    if (bound.units[i].is_state) acc.push_back({i, false, &bound.units[i]});
  }
  for (std::size_t i = 0; i < topology.landmarks.size(); ++i) {
    if (bound.landmarks[i].is_state) acc.push_back({i, true, &bound.landmarks[i]});
  }
  Report report;
  report.trials = options.trials;
  std::vector<double> trial_nees_per_dof;
  std::mt19937_64 rng(options.seed);
  for (int t = 0; t < options.trials; ++t) {
    const Problem sample = sample_problem(topology, truth, rng, options.outliers);
    auto solution = solve(sample);
    if (!solution) {
      if (report.failed_trials++ == 0) report.first_failure = solution.error().describe();
      continue;
    }
    double trial_nees = 0.0;
    double trial_dof = 0.0;
    for (NodeAcc& a : acc) {
      if (const auto n = accumulate(a, *solution, truth)) {
        trial_nees += n->first;
        trial_dof += n->second;
      }
    }
    if (trial_dof > 0.0) trial_nees_per_dof.push_back(trial_nees / trial_dof);
  }
  if (report.failed_trials == options.trials) {
    return make_error(ErrorKind::protocol, "every trial failed; first: " + report.first_failure);
  }
  summarise(acc, topology, report);
  nees_interval(trial_nees_per_dof, report);
  return report;
}

nlohmann::json report_to_json(const Report& r) {
  nlohmann::json nodes = nlohmann::json::array();
  for (const NodeStats& s : r.nodes) {
    nlohmann::json n = {
        {"id", s.id},
        {"kind", s.is_landmark ? "landmark" : "unit"},
        {"resolution", s.resolution == Resolution::full_pose ? "full_pose" : "position_only"},
        {"trials_resolved", s.trials_resolved},
        {"rmse_position_mm", s.rmse_position_mm},
        {"crlb_position_mm", s.crlb_position_mm},
        {"ratio_position", s.ratio_position},
        {"claimed_position_mm", s.claimed_position_mm},
        {"nees_mean", s.nees_mean},
        {"nees_dof", s.nees_dof},
        {"nees_band_95", {s.nees_low, s.nees_high}},
        {"nees_invalid", s.nees_invalid}};
    if (s.resolution == Resolution::full_pose) {
      n["rmse_phi_rad"] = s.rmse_phi_rad;
      n["crlb_phi_rad"] = s.crlb_phi_rad;
      n["ratio_phi"] = s.ratio_phi;
    }
    nodes.push_back(std::move(n));
  }
  return {{"trials", r.trials},
          {"failed_trials", r.failed_trials},
          {"network",
           {{"rmse_position_mm", r.rmse_position_mm},
            {"crlb_position_mm", r.crlb_position_mm},
            {"ratio_position", r.ratio_position},
            {"nees_per_dof", r.nees_per_dof},
            {"nees_per_dof_band_95", {r.nees_per_dof_low, r.nees_per_dof_high}},
            {"nees_per_dof_ci_95", {r.nees_per_dof_ci_low, r.nees_per_dof_ci_high}},
            {"nodes_nees_in_band", r.nodes_nees_in_band},
            {"nodes", r.nodes.size()}}},
          {"nodes", nodes}};
}

}  // namespace swarmloc::accuracy
