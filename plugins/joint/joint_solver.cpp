#include "joint_solver.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "json_params.hpp"
#include "selected_inverse.hpp"
#include "swarmloc/geometry/angle.hpp"

namespace swarmloc::joint {
namespace {

using geometry::kPi;
// Angles live in [-π, π) (thesis §4.3, after eq. 4.52); residuals are wrapped so that a bearing
// of +3.14 against a prediction of -3.14 is a small error, not 2π.
using geometry::wrap_angle;

std::string describe_unit(const swl_problem& p, std::uint32_t i) {
  std::string s = "unit " + std::to_string(i);
  if (p.units[i].id != nullptr) s += " (" + std::string(p.units[i].id) + ")";
  return s;
}

bool finite(double v) {
  return std::isfinite(v);
}

bool validate(const swl_problem& p, std::string& error) {
  if (p.unit_count > 0 && p.units == nullptr) return error = "units is NULL", false;
  if (p.landmark_count > 0 && p.landmarks == nullptr) return error = "landmarks is NULL", false;
  if (p.measurement_count > 0 && p.measurements == nullptr) {
    return error = "measurements is NULL", false;
  }
  std::unordered_map<std::string_view, std::uint32_t> seen;
  for (std::uint32_t i = 0; i < p.unit_count; ++i) {
    const swl_unit& u = p.units[i];
    if (u.id == nullptr || u.id[0] == '\0') {
      return error = "unit " + std::to_string(i) + ": id is missing", false;
    }
    if (!seen.emplace(u.id, i).second) {
      return error = describe_unit(p, i) + ": duplicate id", false;
    }
    if (u.known == 0) continue;
    for (int k = 0; k < 3; ++k) {
      if (!finite(u.pose[k])) return error = describe_unit(p, i) + ": pose is not finite", false;
    }
    for (int r = 0; r < 3; ++r) {
      if (!(u.cov[r * 4] >= 0.0)) {
        return error = describe_unit(p, i) + ": cov diagonal must be finite and >= 0", false;
      }
      for (int c = 0; c < 3; ++c) {
        const double a = u.cov[r * 3 + c];
        const double b = u.cov[c * 3 + r];
        if (!finite(a)) return error = describe_unit(p, i) + ": cov is not finite", false;
        if (std::abs(a - b) > 1e-9 * (1.0 + std::abs(a) + std::abs(b))) {
          return error = describe_unit(p, i) + ": cov is not symmetric", false;
        }
      }
    }
  }
  for (std::uint32_t i = 0; i < p.landmark_count; ++i) {
    const swl_landmark& l = p.landmarks[i];
    if (l.id == nullptr || l.id[0] == '\0') {
      return error = "landmark " + std::to_string(i) + ": id is missing", false;
    }
    if (!seen.emplace(l.id, p.unit_count + i).second) {
      return error = "landmark " + std::to_string(i) + " (" + l.id + "): duplicate id", false;
    }
  }
  const std::uint32_t nodes = p.unit_count + p.landmark_count;
  for (std::uint32_t k = 0; k < p.measurement_count; ++k) {
    const swl_measurement& m = p.measurements[k];
    const std::string where = "measurement " + std::to_string(k) + ": ";
    if (m.from >= p.unit_count) return error = where + "from is not a unit index", false;
    if (m.to >= nodes) return error = where + "to is not a unit or landmark index", false;
    if (m.to == m.from) return error = where + "a unit cannot measure itself", false;
    if (!finite(m.rho) || m.rho < 0.0) return error = where + "rho must be finite and >= 0", false;
    if (!finite(m.theta)) return error = where + "theta is not finite", false;
    if (!finite(m.sigma_rho) || !(m.sigma_rho > 0.0)) {
      return error = where + "sigma_rho must be finite and > 0", false;
    }
    if (!finite(m.sigma_theta) || !(m.sigma_theta > 0.0)) {
      return error = where + "sigma_theta must be finite and > 0", false;
    }
  }
  return true;
}

struct Node {
  bool is_unit = false;
  bool has_position = false;
  bool has_heading = false;
  bool fixed = false;  // known exactly (or the gauge): not a variable
  bool prior = false;  // known with a covariance: a variable with a prior factor
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  double phi = 0.0;
  int pos_var = -1;  // index of x in the state (y follows), -1 if not a variable
  int phi_var = -1;
  Eigen::Vector3d prior_mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d prior_information = Eigen::Matrix3d::Zero();
};

Eigen::Vector2d direction(double angle) {
  return {std::cos(angle), std::sin(angle)};
}

// Consensus of candidate values: the candidate agreeing (within the gates) with the most others
// wins, and the mean of those that agree with it is returned. A missed-landmark range or a
// 1 cm weak return makes a candidate that nobody else supports, so one outlier cannot start
// the solve in the wrong basin (the thesis §5.1.2 outliers). `distance` is the disagreement.
template <class T, class Distance, class Mean>
T consensus(const std::vector<T>& candidates, const std::vector<double>& gates,
            const Distance& distance, const Mean& mean) {
  std::size_t best = 0;
  int best_support = -1;
  for (std::size_t a = 0; a < candidates.size(); ++a) {
    int support = 0;
    for (std::size_t b = 0; b < candidates.size(); ++b) {
      if (distance(candidates[a], candidates[b]) <= std::max(gates[a], gates[b])) ++support;
    }
    if (support > best_support || (support == best_support && gates[a] < gates[best])) {
      best = a;
      best_support = support;
    }
  }
  std::vector<T> inliers;
  for (std::size_t b = 0; b < candidates.size(); ++b) {
    if (distance(candidates[best], candidates[b]) <= std::max(gates[best], gates[b])) {
      inliers.push_back(candidates[b]);
    }
  }
  return mean(inliers);
}

Eigen::Vector2d mean_point(const std::vector<Eigen::Vector2d>& v) {
  Eigen::Vector2d s = Eigen::Vector2d::Zero();
  for (const auto& x : v) s += x;
  return s / static_cast<double>(v.size());
}

double circular_mean(const std::vector<double>& v) {
  double s = 0.0;
  double c = 0.0;
  for (double a : v) {
    s += std::sin(a);
    c += std::cos(a);
  }
  return wrap_angle(std::atan2(s, c));
}

using Outgoing = std::vector<std::vector<std::uint32_t>>;  // measurement indices by measuring unit

struct BearingLine {
  Eigen::Vector2d origin;
  double angle;
  double sigma;  // lateral σ at the target, mm
};

// Candidate positions of each unpositioned node from this pass's readings, with their gates.
struct PositionCandidates {
  std::vector<std::vector<Eigen::Vector2d>> points;
  std::vector<std::vector<double>> gates;
  std::vector<std::vector<BearingLine>> lines;
};

// Bearing lines from two or more directions fix a point without any range: the answer
// when the ranges disagree with no majority (one of two readings is an outlier).
std::optional<Eigen::Vector2d> intersection(const std::vector<BearingLine>& lines) {
  if (lines.size() < 2) return std::nullopt;
  Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  Eigen::Matrix2d shape = Eigen::Matrix2d::Zero();
  for (const BearingLine& l : lines) {
    const Eigen::Vector2d normal(-std::sin(l.angle), std::cos(l.angle));
    const Eigen::Matrix2d nn = normal * normal.transpose();
    a += nn / (l.sigma * l.sigma);
    b += nn * l.origin / (l.sigma * l.sigma);
    shape += nn;
  }
  // Lines within ~15° of each other intersect too vaguely to help.
  if (shape.selfadjointView<Eigen::Lower>().eigenvalues().minCoeff() <
      0.065 * static_cast<double>(lines.size())) {
    return std::nullopt;
  }
  return a.ldlt().solve(b);
}

PositionCandidates position_candidates(const swl_problem& p, const std::vector<Node>& nodes) {
  const std::size_t n = nodes.size();
  PositionCandidates c{std::vector<std::vector<Eigen::Vector2d>>(n),
                       std::vector<std::vector<double>>(n),
                       std::vector<std::vector<BearingLine>>(n)};
  for (std::uint32_t k = 0; k < p.measurement_count; ++k) {
    const swl_measurement& m = p.measurements[k];
    const Node& from = nodes[m.from];
    if (!from.has_position || !from.has_heading || nodes[m.to].has_position) continue;
    c.points[m.to].push_back(from.p + m.rho * direction(from.phi + m.theta));
    // 4σ of this candidate plus slack for the error already in its source.
    c.gates[m.to].push_back(4.0 * (m.sigma_rho + m.rho * m.sigma_theta) + 50.0);
    c.lines[m.to].push_back({from.p, from.phi + m.theta, std::max(m.rho, 1.0) * m.sigma_theta});
  }
  for (std::size_t j = 0; j < n; ++j) {
    if (auto x = intersection(c.lines[j])) {
      c.points[j].push_back(*x);
      c.gates[j].push_back(*std::max_element(c.gates[j].begin(), c.gates[j].end()));
    }
  }
  return c;
}

// Step 1. Nodes with the most candidates go first (up to three: enough for a consensus), so
// that a node is not started from a single, possibly outlying, reading while more are coming.
bool place_positions(std::vector<Node>& nodes, const PositionCandidates& c) {
  const auto point_distance = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - b).norm();
  };
  std::size_t wanted = 0;
  for (const auto& v : c.points) wanted = std::max(wanted, std::min<std::size_t>(v.size(), 3));
  bool changed = false;
  for (std::size_t j = 0; j < nodes.size(); ++j) {
    if (c.points[j].empty() || c.points[j].size() < wanted) continue;
    nodes[j].p = consensus(c.points[j], c.gates[j], point_distance, mean_point);
    nodes[j].has_position = true;
    changed = true;
  }
  return changed;
}

double angle_distance(double a, double b) {
  return std::abs(wrap_angle(a - b));
}

// Step 2: the heading of positioned unit u from its readings `seen` of positioned nodes.
double heading_of(const swl_problem& p, const std::vector<Node>& nodes, std::uint32_t u,
                  const std::vector<std::uint32_t>& seen, const Outgoing& outgoing) {
  std::vector<double> headings;
  std::vector<double> gates;
  // Inter-calibration with a unit that has a full pose and measured us back (eq. 4.49):
  // φ_C = π + φ_i + θ_iC − θ_Ci uses no position, so the lateral error of our own
  // position (large where chains from different anchors meet) does not leak into φ.
  for (std::uint32_t k : seen) {
    const swl_measurement& m = p.measurements[k];
    if (m.to >= p.unit_count || !nodes[m.to].has_heading) continue;
    for (std::uint32_t r : outgoing[m.to]) {
      const swl_measurement& back = p.measurements[r];
      if (back.to != u) continue;
      headings.push_back(kPi + nodes[m.to].phi + back.theta - m.theta);
      gates.push_back(4.0 * std::hypot(m.sigma_theta, back.sigma_theta) + 0.01);
      break;
    }
  }
  if (!headings.empty()) return consensus(headings, gates, angle_distance, circular_mean);
  for (std::uint32_t k : seen) {
    const swl_measurement& m = p.measurements[k];
    const Eigen::Vector2d d = nodes[m.to].p - nodes[u].p;
    headings.push_back(std::atan2(d.y(), d.x()) - m.theta);
    gates.push_back(4.0 * m.sigma_theta + 100.0 / std::max(d.norm(), 100.0));
  }
  return consensus(headings, gates, angle_distance, circular_mean);
}

// Step 3, resection: the rigid transform taking unit u's frame points rho·(cos θ, sin θ) onto
// the world positions of what it measured. False when all its targets are at one point
// (rotation undetermined).
bool resect(const swl_problem& p, std::vector<Node>& nodes, std::uint32_t u,
            const std::vector<std::uint32_t>& seen) {
  Eigen::Vector2d q_mean = Eigen::Vector2d::Zero();
  Eigen::Vector2d w_mean = Eigen::Vector2d::Zero();
  for (std::uint32_t k : seen) {
    const swl_measurement& m = p.measurements[k];
    q_mean += m.rho * direction(m.theta);
    w_mean += nodes[m.to].p;
  }
  q_mean /= static_cast<double>(seen.size());
  w_mean /= static_cast<double>(seen.size());
  double cross = 0.0;
  double dot = 0.0;
  double spread = 0.0;
  for (std::uint32_t k : seen) {
    const swl_measurement& m = p.measurements[k];
    const Eigen::Vector2d q = m.rho * direction(m.theta) - q_mean;
    const Eigen::Vector2d w = nodes[m.to].p - w_mean;
    cross += q.x() * w.y() - q.y() * w.x();
    dot += q.dot(w);
    spread += w.squaredNorm();
  }
  if (spread < 1e-6) return false;
  Node& unit = nodes[u];
  unit.phi = wrap_angle(std::atan2(cross, dot));
  const Eigen::Rotation2Dd rotation(unit.phi);
  unit.p = w_mean - (rotation * q_mean);
  unit.has_position = true;
  unit.has_heading = true;
  return true;
}

// Steps 2 and 3 for every unit without a heading that measured a positioned node. As in
// step 1, positioned units with the most such readings (up to three) go first.
bool fix_headings(const swl_problem& p, std::vector<Node>& nodes, const Outgoing& outgoing) {
  std::vector<std::vector<std::uint32_t>> seen_by(p.unit_count);
  std::size_t wanted_headings = 0;
  for (std::uint32_t u = 0; u < p.unit_count; ++u) {
    if (nodes[u].has_heading) continue;
    for (std::uint32_t k : outgoing[u]) {
      if (nodes[p.measurements[k].to].has_position) seen_by[u].push_back(k);
    }
    if (nodes[u].has_position) {
      wanted_headings = std::max(wanted_headings, std::min<std::size_t>(seen_by[u].size(), 3));
    }
  }
  bool changed = false;
  for (std::uint32_t u = 0; u < p.unit_count; ++u) {
    Node& unit = nodes[u];
    const std::vector<std::uint32_t>& seen = seen_by[u];
    if (unit.has_heading || seen.empty()) continue;
    if (!unit.has_position) {
      changed = resect(p, nodes, u, seen) || changed;
    } else if (seen.size() >= wanted_headings) {
      unit.phi = heading_of(p, nodes, u, seen, outgoing);
      unit.has_heading = true;
      changed = true;
    }
  }
  return changed;
}

// Sequential initialiser (our own, not the gaussian plugin: no plugin loads another). It also
// decides what is observable, by the same chain of reasoning as thesis Fig. 3.1:
//  1. a node measured by a unit with a full pose gets a position (eq. 4.35);
//  2. a positioned unit that measures a positioned node gets a heading (eq. 4.49);
//  3. an unpositioned unit that measures two or more distinct positioned nodes gets its full
//     pose by 2-D Procrustes (resection: its own ranges and bearings fix it rigidly).
// Repeated until nothing changes. Several candidates for one value are combined by consensus
// (above); Gauss-Newton then does the real fusion.
void initialise(const swl_problem& p, std::vector<Node>& nodes) {
  Outgoing outgoing(p.unit_count);
  for (std::uint32_t k = 0; k < p.measurement_count; ++k) {
    outgoing[p.measurements[k].from].push_back(k);
  }
  bool changed = true;
  while (changed) {
    changed = place_positions(nodes, position_candidates(p, nodes));  // step 1
    changed = fix_headings(p, nodes, outgoing) || changed;            // steps 2 and 3
  }
}

using plugin_common::Ldlt;
using plugin_common::robust_cost;
using plugin_common::robust_weight;
using plugin_common::SelectedInverse;
using plugin_common::SparseMatrix;

// One range-bearing factor: the five state entries it touches (x_i, y_i, φ_i, x_j, y_j; -1
// where fixed) and where each lower-triangle product lands in H's value array.
struct Factor {
  std::uint32_t measurement = 0;
  std::array<int, 5> var{};
  std::array<int, 15> slot{};
};

struct PriorFactor {
  std::uint32_t node = 0;
  std::array<int, 3> var{};
  std::array<int, 6> slot{};
};

constexpr std::array<std::array<int, 2>, 15> kPairs5 = {{{0, 0},
                                                         {1, 0},
                                                         {1, 1},
                                                         {2, 0},
                                                         {2, 1},
                                                         {2, 2},
                                                         {3, 0},
                                                         {3, 1},
                                                         {3, 2},
                                                         {3, 3},
                                                         {4, 0},
                                                         {4, 1},
                                                         {4, 2},
                                                         {4, 3},
                                                         {4, 4}}};
constexpr std::array<std::array<int, 2>, 6> kPairs3 = {
    {{0, 0}, {1, 0}, {1, 1}, {2, 0}, {2, 1}, {2, 2}}};

class Problem {
 public:
  Problem(const swl_problem& p, std::vector<Node>& nodes, const Options& o)
      : p_(p), nodes_(nodes), options_(o) {}

  // Numbers the variables, lists the factors and builds H's (lower) sparsity pattern.
  void build() {
    int n = 0;
    for (Node& node : nodes_) {
      if (node.fixed) continue;
      if (node.has_position) {
        node.pos_var = n;
        n += 2;
      }
      if (node.is_unit && node.has_heading) node.phi_var = n++;
    }
    size_ = n;
    std::vector<Eigen::Triplet<double, int>> pattern;
    for (int v = 0; v < n; ++v) pattern.emplace_back(v, v, 0.0);
    for (std::uint32_t k = 0; k < p_.measurement_count; ++k) {
      const swl_measurement& m = p_.measurements[k];
      const Node& from = nodes_[m.from];
      const Node& to = nodes_[m.to];
      if (!from.has_position || !from.has_heading || !to.has_position) continue;
      Factor f;
      f.measurement = k;
      f.var = {from.pos_var, from.pos_var < 0 ? -1 : from.pos_var + 1, from.phi_var, to.pos_var,
               to.pos_var < 0 ? -1 : to.pos_var + 1};
      if (std::all_of(f.var.begin(), f.var.end(), [](int v) { return v < 0; })) continue;
      for (auto [a, b] : kPairs5) add_pair(pattern, f.var[a], f.var[b]);
      factors_.push_back(f);
    }
    for (std::uint32_t i = 0; i < nodes_.size(); ++i) {
      if (!nodes_[i].prior) continue;
      PriorFactor f;
      f.node = i;
      f.var = {nodes_[i].pos_var, nodes_[i].pos_var + 1, nodes_[i].phi_var};
      for (auto [a, b] : kPairs3) add_pair(pattern, f.var[a], f.var[b]);
      priors_.push_back(f);
    }
    h_.resize(n, n);
    h_.setFromTriplets(pattern.begin(), pattern.end());
    h_.makeCompressed();
    for (Factor& f : factors_) {
      for (std::size_t s = 0; s < kPairs5.size(); ++s) {
        f.slot[s] = slot(f.var[kPairs5[s][0]], f.var[kPairs5[s][1]]);
      }
    }
    for (PriorFactor& f : priors_) {
      for (std::size_t s = 0; s < kPairs3.size(); ++s) {
        f.slot[s] = slot(f.var[kPairs3[s][0]], f.var[kPairs3[s][1]]);
      }
    }
    diagonal_slot_.resize(static_cast<std::size_t>(n));
    for (int v = 0; v < n; ++v) diagonal_slot_[static_cast<std::size_t>(v)] = slot(v, v);
    b_.resize(n);
  }

  [[nodiscard]] int size() const { return size_; }
  [[nodiscard]] std::size_t factor_count() const { return factors_.size(); }

  // Robust cost at the current state; with `linearize` also fills H and b (H Δ = b is the
  // Gauss-Newton step).
  double evaluate(Loss loss, bool linearize, std::uint32_t* downweighted = nullptr) {
    double* hv = h_.valuePtr();
    if (linearize) {
      std::fill(hv, hv + h_.nonZeros(), 0.0);
      b_.setZero();
    }
    const double k = options_.loss_scale;
    double cost = 0.0;
    std::uint32_t down = 0;
    for (const Factor& f : factors_) {
      const swl_measurement& m = p_.measurements[f.measurement];
      const Node& from = nodes_[m.from];
      const Node& to = nodes_[m.to];
      const Eigen::Vector2d d = to.p - from.p;
      const double q = std::max(d.squaredNorm(), 1e-12);
      const double rho = std::sqrt(q);
      const double e_rho = m.rho - rho;
      const double e_theta = wrap_angle(m.theta - (std::atan2(d.y(), d.x()) - from.phi));
      const double r_rho = e_rho / m.sigma_rho;
      const double r_theta = e_theta / m.sigma_theta;
      cost += robust_cost(loss, k, r_rho) + robust_cost(loss, k, r_theta);
      if (!linearize) continue;
      const double w_rho = robust_weight(loss, k, r_rho) / (m.sigma_rho * m.sigma_rho);
      const double w_theta = robust_weight(loss, k, r_theta) / (m.sigma_theta * m.sigma_theta);
      if (w_rho * m.sigma_rho * m.sigma_rho < 0.5 ||
          w_theta * m.sigma_theta * m.sigma_theta < 0.5) {
        ++down;
      }
      // Jacobians of the predicted range and bearing over (x_i, y_i, φ_i, x_j, y_j).
      const std::array<double, 5> j_rho = {-d.x() / rho, -d.y() / rho, 0.0, d.x() / rho,
                                           d.y() / rho};
      const std::array<double, 5> j_theta = {d.y() / q, -d.x() / q, -1.0, -d.y() / q, d.x() / q};
      for (std::size_t s = 0; s < kPairs5.size(); ++s) {
        if (f.slot[s] < 0) continue;
        const int a = kPairs5[s][0];
        const int c = kPairs5[s][1];
        hv[f.slot[s]] +=
            w_rho * j_rho[static_cast<std::size_t>(a)] * j_rho[static_cast<std::size_t>(c)] +
            w_theta * j_theta[static_cast<std::size_t>(a)] * j_theta[static_cast<std::size_t>(c)];
      }
      for (std::size_t a = 0; a < 5; ++a) {
        if (f.var[a] >= 0)
          b_(f.var[a]) += w_rho * j_rho[a] * e_rho + w_theta * j_theta[a] * e_theta;
      }
    }
    for (const PriorFactor& f : priors_) {
      const Node& node = nodes_[f.node];
      const Eigen::Vector3d e(node.prior_mean.x() - node.p.x(), node.prior_mean.y() - node.p.y(),
                              wrap_angle(node.prior_mean.z() - node.phi));
      cost += e.dot(node.prior_information * e);
      if (!linearize) continue;
      for (std::size_t s = 0; s < kPairs3.size(); ++s) {
        hv[f.slot[s]] += node.prior_information(kPairs3[s][0], kPairs3[s][1]);
      }
      const Eigen::Vector3d g = node.prior_information * e;
      for (int a = 0; a < 3; ++a) b_(f.var[static_cast<std::size_t>(a)]) += g(a);
    }
    if (downweighted != nullptr) *downweighted = down;
    return cost;
  }

  void apply(const Eigen::VectorXd& step) {
    for (Node& node : nodes_) {
      if (node.pos_var >= 0) node.p += step.segment<2>(node.pos_var);
      if (node.phi_var >= 0) node.phi = wrap_angle(node.phi + step(node.phi_var));
    }
  }

  // Levenberg-Marquardt (Nielsen's damping update) on H + λ·diag(H).
  bool minimise(Loss loss, Report& report, std::string& error) {
    if (size_ == 0) return true;
    double cost = evaluate(loss, true);
    SparseMatrix damped = h_;
    solver_.analyzePattern(damped);
    double max_diagonal = 0.0;
    for (int s : diagonal_slot_) max_diagonal = std::max(max_diagonal, h_.valuePtr()[s]);
    double lambda = 1e-8 * max_diagonal;
    double nu = 2.0;
    std::vector<Node> saved;
    for (int it = 0; it < options_.max_iterations; ++it) {
      ++report.iterations;
      std::copy(h_.valuePtr(), h_.valuePtr() + h_.nonZeros(), damped.valuePtr());
      for (int s : diagonal_slot_) {
        damped.valuePtr()[s] += lambda * std::max(h_.valuePtr()[s], 1e-12 * max_diagonal);
      }
      solver_.factorize(damped);
      if (solver_.info() != Eigen::Success || (solver_.vectorD().array() <= 0.0).any()) {
        lambda = std::max(lambda * nu, 1e-12 * max_diagonal + 1e-12);
        nu *= 2.0;
        continue;
      }
      const Eigen::VectorXd step = solver_.solve(b_);
      const Eigen::VectorXd damping = (damped.diagonal() - h_.diagonal()).cwiseProduct(step);
      const double predicted = step.dot(b_ + damping);
      saved = nodes_;
      apply(step);
      const double trial = evaluate(loss, false);
      const double actual = cost - trial;
      if (actual >= 0.0 && predicted > 0.0) {
        const double gain = actual / predicted;
        lambda *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * gain - 1.0, 3));
        nu = 2.0;
        cost = evaluate(loss, true);
        double whitened = 0.0;
        for (int v = 0; v < size_; ++v) {
          whitened = std::max(
              whitened, std::abs(step(v)) *
                            std::sqrt(h_.valuePtr()[diagonal_slot_[static_cast<std::size_t>(v)]]));
        }
        if (whitened < options_.step_tolerance || actual <= 1e-10 * (1.0 + cost)) break;
      } else {
        nodes_ = saved;
        lambda *= nu;
        nu *= 2.0;
        if (!std::isfinite(lambda) || lambda > 1e30 * (1.0 + max_diagonal)) {
          error = "Levenberg-Marquardt did not converge";
          return false;
        }
      }
    }
    return true;
  }

  // Marginal covariances from the information matrix at the solution (weights included).
  bool covariances(Loss loss, SelectedInverse& inverse, std::uint32_t& downweighted,
                   std::string& error) {
    evaluate(loss, true, &downweighted);
    if (size_ == 0) return true;
    Ldlt ldlt;
    ldlt.compute(h_);
    const bool ok = ldlt.info() == Eigen::Success && inverse.compute(ldlt);
    if (ok) return true;
    // Name the node owning the first non-positive pivot.
    int bad = 0;
    for (int j = 0; j < size_; ++j) {
      if (!(ldlt.vectorD()(j) > 0.0)) {
        bad = j;
        break;
      }
    }
    int original = 0;
    for (int v = 0; v < size_; ++v) {
      if (ldlt.permutationP().indices()(v) == bad) original = v;
    }
    for (std::uint32_t i = 0; i < nodes_.size(); ++i) {
      const Node& node = nodes_[i];
      if ((node.pos_var >= 0 && (original == node.pos_var || original == node.pos_var + 1)) ||
          original == node.phi_var) {
        const char* id = i < p_.unit_count ? p_.units[i].id : p_.landmarks[i - p_.unit_count].id;
        error =
            std::string("information matrix is singular: the geometry does not determine ") + id;
        return false;
      }
    }
    error = "information matrix is singular";
    return false;
  }

 private:
  static void add_pair(std::vector<Eigen::Triplet<double, int>>& pattern, int a, int b) {
    if (a < 0 || b < 0) return;
    pattern.emplace_back(std::max(a, b), std::min(a, b), 0.0);
  }

  int slot(int a, int b) const {
    if (a < 0 || b < 0) return -1;
    const int r = std::max(a, b);
    const int c = std::min(a, b);
    const int* inner = h_.innerIndexPtr();
    const int* first = inner + h_.outerIndexPtr()[c];
    const int* last = inner + h_.outerIndexPtr()[c + 1];
    const int* it = std::lower_bound(first, last, r);
    return static_cast<int>(it - inner);
  }

  const swl_problem& p_;
  std::vector<Node>& nodes_;
  const Options& options_;
  int size_ = 0;
  std::vector<Factor> factors_;
  std::vector<PriorFactor> priors_;
  std::vector<int> diagonal_slot_;
  SparseMatrix h_;
  Eigen::VectorXd b_;
  Ldlt solver_;
};

}  // namespace

bool parse_options(const char* params_json, Options& options, std::string& error) {
  options = Options{};
  nlohmann::json j;
  if (!plugin_common::params_object(params_json, j, error)) return false;
  for (const auto& [key, value] : j.items()) {
    if (key == "loss") {
      if (!value.is_string() ||
          !plugin_common::parse_loss(value.get<std::string>(), options.loss)) {
        error = "params.loss: expected \"none\", \"huber\" or \"cauchy\"";
        return false;
      }
    } else if (key == "loss_scale") {
      if (!value.is_number() || !(value.get<double>() > 0.0) ||
          !std::isfinite(value.get<double>())) {
        error = "params.loss_scale: expected a number > 0 (in measurement sigmas)";
        return false;
      }
      options.loss_scale = value.get<double>();
    } else if (key == "max_iterations") {
      if (!plugin_common::integer_param(key, value, 1, 10000, options.max_iterations, error))
        return false;
    } else if (key == "gauge") {
      if (!value.is_string() || value.get<std::string>().empty()) {
        error = "params.gauge: expected a unit id";
        return false;
      }
      options.gauge_unit = value.get<std::string>();
    } else if (key == "covariance") {
      if (!plugin_common::boolean_param(key, value, options.compute_covariance, error))
        return false;
    } else {
      error = "params." + key + ": unknown parameter (known: loss, loss_scale, " +
              "max_iterations, gauge, covariance)";
      return false;
    }
  }
  return true;
}

namespace {

// The known units' poses: fixed without a covariance, else a prior. False (with `error`) on a
// covariance that is not positive semi-definite.
bool place_known_units(const swl_problem& p, std::vector<Node>& nodes, bool& any_known,
                       std::string& error) {
  for (std::uint32_t i = 0; i < p.unit_count; ++i) {
    Node& node = nodes[i];
    node.is_unit = true;
    const swl_unit& u = p.units[i];
    if (u.known == 0) continue;
    any_known = true;
    node.has_position = node.has_heading = true;
    node.p = {u.pose[0], u.pose[1]};
    node.phi = wrap_angle(u.pose[2]);
    const Eigen::Matrix3d cov =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(u.cov);
    if (cov.isZero(0.0)) {
      node.fixed = true;
      continue;
    }
    // A zero variance next to non-zero ones means "exact in that direction"; a tiny floor
    // (1 µm², 1 µrad²) keeps the prior invertible without changing any result measurably.
    const Eigen::Matrix3d floored =
        cov + Eigen::Vector3d(1e-6, 1e-6, 1e-12).asDiagonal().toDenseMatrix();
    Eigen::LLT<Eigen::Matrix3d> llt(floored);
    if (llt.info() != Eigen::Success) {
      error = describe_unit(p, i) + ": cov is not positive semi-definite";
      return false;
    }
    node.prior = true;
    node.prior_mean = {node.p.x(), node.p.y(), node.phi};
    node.prior_information = llt.solve(Eigen::Matrix3d::Identity());
  }
  for (std::uint32_t i = 0; i < p.landmark_count; ++i) nodes[p.unit_count + i].is_unit = false;
  return true;
}

// No unit known: the world frame is the frame of the named unit (thesis §3.1), the first
// without a name.
bool fix_gauge(const swl_problem& p, const Options& options, std::vector<Node>& nodes,
               std::string& error) {
  std::uint32_t gauge = 0;
  if (!options.gauge_unit.empty()) {
    gauge = p.unit_count;
    for (std::uint32_t i = 0; i < p.unit_count; ++i) {
      if (options.gauge_unit == p.units[i].id) gauge = i;
    }
    if (gauge == p.unit_count) {
      error = "params.gauge: no unit with id \"" + options.gauge_unit + "\"";
      return false;
    }
  }
  nodes[gauge].has_position = nodes[gauge].has_heading = nodes[gauge].fixed = true;
  return true;
}

// The nodes' estimates into `out`, with their marginal covariances when computed.
void write_solution(const swl_problem& p, const std::vector<Node>& nodes, const Options& options,
                    const SelectedInverse& inverse, swl_solution& out) {
  auto marginal = [&](int a, int b) {
    if (a < 0 || b < 0 || !options.compute_covariance) return 0.0;
    return inverse.at(a, b);
  };
  for (std::uint32_t i = 0; i < p.unit_count; ++i) {
    const Node& node = nodes[i];
    swl_unit_estimate& e = out.units[i];
    e = swl_unit_estimate{};
    if (!node.has_position) continue;
    e.pose[0] = node.p.x();
    e.pose[1] = node.p.y();
    if (node.fixed) {
      e.resolution = SWL_FULL_POSE;
      e.pose[2] = node.phi;
      std::copy(p.units[i].cov, p.units[i].cov + 9, e.cov);
      continue;
    }
    const std::array<int, 3> var = {node.pos_var, node.pos_var + 1, node.phi_var};
    e.resolution = node.has_heading ? SWL_FULL_POSE : SWL_POSITION_ONLY;
    e.pose[2] = node.has_heading ? node.phi : 0.0;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        e.cov[r * 3 + c] =
            marginal(var[static_cast<std::size_t>(r)], var[static_cast<std::size_t>(c)]);
      }
    }
  }
  for (std::uint32_t i = 0; i < p.landmark_count; ++i) {
    const Node& node = nodes[p.unit_count + i];
    swl_landmark_estimate& e = out.landmarks[i];
    e = swl_landmark_estimate{};
    if (!node.has_position) continue;
    e.resolution = SWL_POSITION_ONLY;
    e.position[0] = node.p.x();
    e.position[1] = node.p.y();
    const std::array<int, 2> var = {node.pos_var, node.pos_var + 1};
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 2; ++c) {
        e.cov[r * 2 + c] =
            marginal(var[static_cast<std::size_t>(r)], var[static_cast<std::size_t>(c)]);
      }
    }
  }
}

}  // namespace

bool solve(const swl_problem& p, const Options& options, swl_solution& out, std::string& error,
           Report* report_out) {
  Report report;
  if (!validate(p, error)) return false;
  if (out.units == nullptr && p.unit_count > 0) return error = "solution.units is NULL", false;
  if (out.landmarks == nullptr && p.landmark_count > 0) {
    return error = "solution.landmarks is NULL", false;
  }
  std::vector<Node> nodes(p.unit_count + p.landmark_count);
  bool any_known = false;
  if (!place_known_units(p, nodes, any_known, error)) return false;
  if (!any_known && p.unit_count > 0) {
    if (!fix_gauge(p, options, nodes, error)) return false;
    report.used_gauge = true;
  }
  initialise(p, nodes);

  Problem problem(p, nodes, options);
  problem.build();
  report.state_size = static_cast<std::uint32_t>(problem.size());
  report.measurements_used = static_cast<std::uint32_t>(problem.factor_count());
  report.initial_cost = problem.evaluate(options.loss, false);
  // The Cauchy loss is not convex: settle on the convex Huber loss first so that a gross outlier
  // in the initialisation cannot lock the solution into a wrong basin.
  if (options.loss == Loss::kCauchy && !problem.minimise(Loss::kHuber, report, error)) return false;
  if (!problem.minimise(options.loss, report, error)) return false;
  SelectedInverse inverse;
  if (options.compute_covariance &&
      !problem.covariances(options.loss, inverse, report.measurements_downweighted, error)) {
    return false;
  }
  report.final_cost = problem.evaluate(options.loss, false);
  write_solution(p, nodes, options, inverse, out);
  if (report_out != nullptr) *report_out = report;
  return true;
}

}  // namespace swarmloc::joint
