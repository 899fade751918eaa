#include "tracker.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numeric>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "json_params.hpp"
#include "problem_check.hpp"
#include "swarmloc/geometry/angle.hpp"
#include "two_point.hpp"

namespace swarmloc::tracker {
namespace {

using geometry::kPi;
// Angles live in [-π, π) (thesis §4.3); innovations are wrapped.
using geometry::wrap_angle;

// State layout within a track.
constexpr int kX = 0;
constexpr int kY = 1;
constexpr int kVx = 2;
constexpr int kVy = 3;
constexpr int kPhi = 4;
constexpr int kOmega = 5;
// The longest prediction step between two nonholonomic pseudo-measurements (s).
constexpr double kConstraintStepS = 0.25;
// ... and the largest heading σ it is applied at (rad).
constexpr double kConstraintMaxHeadingSigma = 0.2;
// A unit's heading σ beyond which its next reading restarts the heading (rad).
constexpr double kHeadingLostSigma = 0.5;

using plugin_common::node_key;
using plugin_common::nonnegative_number;
using plugin_common::positive_number;

Eigen::Matrix3d known_cov(const swl_unit& u) {
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(u.cov);
}

// Predicts a (state, covariance) pair forward by dt with the constant-velocity model:
// F = [1 dt; 0 1] on (x, vx), (y, vy), (φ, ω); Q the white-noise-acceleration blocks
// q·[dt³/3 dt²/2; dt²/2 dt]. F P Fᵀ is done by row and column operations: O(n²).
template <class Tracks>
void predict_state(const Tracks& tracks, const Options& o, double dt, Eigen::VectorXd& x,
                   Eigen::MatrixXd& p) {
  if (!(dt > 0.0)) return;
  struct Pair {
    int a, b;
    double q;
    bool velocity;  // a position/velocity pair (mean reversion applies), else heading/turn rate
  };
  std::vector<Pair> pairs;
  for (const auto& t : tracks) {
    pairs.push_back({t.offset + kX, t.offset + kVx, o.accel_noise, true});
    pairs.push_back({t.offset + kY, t.offset + kVy, o.accel_noise, true});
    if (t.unit) pairs.push_back({t.offset + kPhi, t.offset + kOmega, o.heading_noise, false});
  }
  // With velocity mean reversion the (position, velocity) transition is
  // [1 τ(1−a); 0 a], a = e^(−dt/τ) (ω keeps the constant-rate model).
  const double a = o.velocity_tau_s > 0.0 ? std::exp(-dt / o.velocity_tau_s) : 1.0;
  const double lead = o.velocity_tau_s > 0.0 ? o.velocity_tau_s * (1.0 - a) : dt;
  for (const Pair& q : pairs) {
    const bool damped = q.velocity && o.velocity_tau_s > 0.0;
    const double step = damped ? lead : dt;
    x(q.a) += step * x(q.b);
    p.row(q.a) += step * p.row(q.b);
    if (damped) {
      x(q.b) *= a;
      p.row(q.b) *= a;
    }
  }
  for (const Pair& q : pairs) {
    const bool damped = q.velocity && o.velocity_tau_s > 0.0;
    p.col(q.a) += (damped ? lead : dt) * p.col(q.b);
    if (damped) p.col(q.b) *= a;
  }
  for (const Pair& q : pairs) {
    p(q.a, q.a) += q.q * dt * dt * dt / 3.0;
    p(q.a, q.b) += q.q * dt * dt / 2.0;
    p(q.b, q.a) += q.q * dt * dt / 2.0;
    p(q.b, q.b) += q.q * dt;
  }
  for (const auto& t : tracks) {
    if (t.unit) x(t.offset + kPhi) = wrap_angle(x(t.offset + kPhi));
  }
}

}  // namespace

bool parse_options(const char* params_json, Options& options, std::string& error) {
  options = Options{};
  nlohmann::json j;
  if (!plugin_common::params_object(params_json, j, error)) return false;
  for (const auto& [key, value] : j.items()) {
    double* target = nullptr;
    if (key == "accel_noise") target = &options.accel_noise;
    if (key == "heading_noise") target = &options.heading_noise;
    if (key == "initial_speed_sigma") target = &options.initial_speed_sigma;
    if (key == "initial_turn_sigma") target = &options.initial_turn_sigma;
    if (key == "gate") target = &options.gate;
    if (key == "velocity_tau_s") target = &options.velocity_tau_s;
    if (target != nullptr) {
      if (!positive_number(value, *target)) {
        error = "params." + key + ": expected a finite number > 0";
        return false;
      }
      continue;
    }
    double* optional = key == "drop_sigma_mm"        ? &options.drop_sigma_mm
                       : key == "bootstrap_window_s" ? &options.bootstrap_window_s
                       : key == "nonholonomic_noise" ? &options.nonholonomic_noise
                                                     : nullptr;
    if (optional != nullptr) {
      if (!nonnegative_number(value, *optional)) {
        error = "params." + key + ": expected a finite number >= 0 (0 turns it off)";
        return false;
      }
      continue;
    }
    if (key == "reinit_after") {
      if (!plugin_common::integer_param(key, value, 1, 1000000, options.reinit_after, error))
        return false;
      continue;
    }
    error = "params." + key + ": unknown parameter (known: accel_noise, heading_noise, " +
            "initial_speed_sigma, initial_turn_sigma, gate, velocity_tau_s, reinit_after, " +
            "bootstrap_window_s, drop_sigma_mm, nonholonomic_noise)";
    return false;
  }
  return true;
}

int Tracker::find(const std::string& key) const {
  for (std::size_t i = 0; i < tracks_.size(); ++i) {
    if (tracks_[i].key == key) return static_cast<int>(i);
  }
  return -1;
}

void Tracker::remove_track(int index) {
  const Track gone = tracks_[static_cast<std::size_t>(index)];
  const int size = gone.unit ? 6 : 4;
  const int n = static_cast<int>(x_.size());
  std::vector<int> keep;
  for (int i = 0; i < n; ++i) {
    if (i < gone.offset || i >= gone.offset + size) keep.push_back(i);
  }
  const Eigen::VectorXd x = x_(keep);
  const Eigen::MatrixXd p = p_(keep, keep);
  x_ = x;
  p_ = p;
  tracks_.erase(tracks_.begin() + index);
  for (Track& t : tracks_) {
    if (t.offset > gone.offset) t.offset -= size;
  }
}

int Tracker::add_track(const std::string& key, bool unit, const Eigen::VectorXd& mean,
                       const Eigen::MatrixXd& cov, const Eigen::MatrixXd& cross) {
  const int n = static_cast<int>(x_.size());
  const int size = unit ? 6 : 4;
  const bool heading = unit && mean.size() == 3;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n + size);
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(n + size, n + size);
  x.head(n) = x_;
  p.topLeftCorner(n, n) = p_;
  std::vector<int> at = {n + kX, n + kY};
  if (heading) at.push_back(n + kPhi);
  x(at) = mean;
  p(at, at) = cov;
  if (cross.cols() == n && n > 0) {
    p(at, Eigen::seqN(0, n)) = cross;
    p(Eigen::seqN(0, n), at) = cross.transpose();
  }
  const double sv = options_.initial_speed_sigma;
  p(n + kVx, n + kVx) = p(n + kVy, n + kVy) = sv * sv;
  if (unit) {
    // Without a bearing the heading is unknown: the whole circle, until a reading fixes it.
    if (!heading) p(n + kPhi, n + kPhi) = kPi * kPi;
    p(n + kOmega, n + kOmega) = options_.initial_turn_sigma * options_.initial_turn_sigma;
  }
  x_ = std::move(x);
  p_ = std::move(p);
  tracks_.push_back({key, unit, heading, n, 0});
  if (unit) placed_.push_back(key);
  return static_cast<int>(tracks_.size()) - 1;
}

void Tracker::predict(double t) {
  if (!std::isfinite(time_)) {
    time_ = t;
    return;
  }
  advance(t - time_, x_, p_);
  time_ = std::max(time_, t);
}

void Tracker::advance(double dt, Eigen::VectorXd& x, Eigen::MatrixXd& p) {
  if (!(dt > 0.0)) return;
  if (!(options_.nonholonomic_noise > 0.0)) {
    predict_state(tracks_, options_, dt, x, p);
    return;
  }
  // The constraint holds all along, not only at the end of a long gap: apply it in steps
  // short enough for the linearisation (a robot turns 0.15 rad in one at 0.6 rad/s).
  const int steps = static_cast<int>(std::ceil(dt / kConstraintStepS));
  for (int i = 0; i < steps; ++i) {
    predict_state(tracks_, options_, dt / steps, x, p);
    constrain_lateral_speed(dt / steps, x, p);
  }
}

void Tracker::constrain_lateral_speed(double dt, Eigen::VectorXd& x, Eigen::MatrixXd& p) {
  const double r = options_.nonholonomic_noise / dt;
  const bool filter = &x == &x_;  // not the output's copy: count what the filter fused
  for (const Track& t : tracks_) {
    if (!t.unit || !t.has_heading) continue;
    const int o = t.offset;
    // Linearised about a heading that may be far off (an unseen turn), the update can as
    // well turn the heading back to front as put it right: no sideways speed holds either
    // way. Wait for the readings to pin the heading first.
    if (!(p(o + kPhi, o + kPhi) <= kConstraintMaxHeadingSigma * kConstraintMaxHeadingSigma))
      continue;
    const double phi = x(o + kPhi), vx = x(o + kVx), vy = x(o + kVy);
    const double c = std::cos(phi), s = std::sin(phi);
    // h(x) = −vx·sin φ + vy·cos φ; ∂h/∂vx = −sin φ, ∂h/∂vy = cos φ, ∂h/∂φ = −(vx·cos φ + vy·sin φ).
    const std::array<int, 3> idx = {o + kVx, o + kVy, o + kPhi};
    const Eigen::Vector3d h(-s, c, -(vx * c + vy * s));
    const Eigen::VectorXd pht = p(Eigen::all, idx) * h;  // n
    const double innovation = -(-vx * s + vy * c);
    const double var = h.dot(pht(idx)) + r;
    if (!(innovation * innovation / var <= options_.gate)) {
      if (filter) ++stats_.constraints_gated;
      continue;
    }
    const Eigen::VectorXd k = pht / var;
    x += k * innovation;
    p -= var * k * k.transpose();
    p = 0.5 * (p + p.transpose()).eval();
    if (filter) ++stats_.constraints;
  }
  for (const Track& t : tracks_) {
    if (t.unit) x(t.offset + kPhi) = wrap_angle(x(t.offset + kPhi));
  }
}

Tracker::Ends Tracker::ends_of(const swl_problem& problem, const swl_measurement& m) const {
  Ends e;
  const swl_unit& from_unit = problem.units[m.from];
  e.from_known = from_unit.known != 0;
  e.to_is_unit = m.to < problem.unit_count;
  e.to_known = e.to_is_unit && problem.units[m.to].known != 0;
  e.to_key = node_key(problem, m.to);
  e.from_track = e.from_known ? -1 : find(node_key(problem, m.from));
  e.to_track = e.to_known ? -1 : find(e.to_key);
  if (e.from_known) {
    e.from_pose = Eigen::Vector3d(from_unit.pose[0], from_unit.pose[1], from_unit.pose[2]);
    e.from_cov = known_cov(from_unit);
  } else if (e.from_track >= 0) {
    set_from_indices(e);
    e.from_pose = Eigen::Vector3d(x_(e.from_idx[0]), x_(e.from_idx[1]), x_(e.from_idx[2]));
    e.from_cov = p_(std::vector<int>(e.from_idx.begin(), e.from_idx.end()),
                    std::vector<int>(e.from_idx.begin(), e.from_idx.end()));
  }
  return e;
}

void Tracker::set_from_indices(Ends& e) const {
  const int o = tracks_[static_cast<std::size_t>(e.from_track)].offset;
  e.from_idx = {o + kX, o + kY, o + kPhi};
}

void Tracker::restart_if_lost(int track) {
  if (track < 0) return;
  // A heading that grew this vague between visits is no prior to linearise about: an EKF
  // update would take any innovation, a quarter turn included. Start it afresh from this
  // reading (eq. 4.49, fix_heading), as for a unit that never had one.
  Track& t = tracks_[static_cast<std::size_t>(track)];
  const int o = t.offset;
  if (t.has_heading && !(p_(o + kPhi, o + kPhi) <= kHeadingLostSigma * kHeadingLostSigma)) {
    t.has_heading = false;
    ++stats_.headings_restarted;
  }
}

void Tracker::process(const swl_problem& problem, const swl_measurement& m) {
  Ends e = ends_of(problem, m);
  restart_if_lost(e.from_track);
  const bool from_full =
      e.from_known ||
      (e.from_track >= 0 && tracks_[static_cast<std::size_t>(e.from_track)].has_heading);
  const bool to_positioned = e.to_known || e.to_track >= 0;
  if (from_full && !to_positioned) {
    initialise_target(m, e);
    ++stats_.fused;
    return;
  }
  if (!e.from_known && e.from_track >= 0 && !from_full && to_positioned) {
    fix_heading(problem, m, e);
    ++stats_.fused;
    return;
  }
  if (!from_full || !to_positioned) {
    // An untracked unit's second reading of a placed node may place it; otherwise the reading
    // waits (bootstrap_window_s) for an end to be placed.
    if (!e.from_known && e.from_track < 0 && to_positioned && two_point(problem, m)) {
      ++stats_.fused;
      return;
    }
    keep(problem, m);
    ++stats_.unusable;
    return;
  }
  update_range_bearing(problem, m, e);
}

void Tracker::initialise_target(const swl_measurement& m, const Ends& e) {
  // Polar conversion (eq. 4.35) with its first-order covariance, and the cross-covariance
  // with the measuring unit's state when that is tracked.
  const double beta = e.from_pose.z() + m.theta;
  const Eigen::Vector2d dir(std::cos(beta), std::sin(beta));
  Eigen::Matrix<double, 2, 3> g;
  g << 1, 0, -m.rho * dir.y(), 0, 1, m.rho * dir.x();
  Eigen::Matrix2d jz;
  jz << dir.x(), -m.rho * dir.y(), dir.y(), m.rho * dir.x();
  const Eigen::Matrix2d r =
      Eigen::Vector2d(m.sigma_rho * m.sigma_rho, m.sigma_theta * m.sigma_theta).asDiagonal();
  const Eigen::Matrix2d cov = jz * r * jz.transpose() + g * e.from_cov * g.transpose();
  Eigen::MatrixXd cross;
  if (e.from_track >= 0) {
    cross = g * p_(std::vector<int>(e.from_idx.begin(), e.from_idx.end()), Eigen::all);
  }
  add_track(e.to_key, e.to_is_unit, e.from_pose.head<2>() + m.rho * dir, cov, cross);
}

void Tracker::fix_heading(const swl_problem& problem, const swl_measurement& m, const Ends& e) {
  // First bearing from a positioned unit to a positioned node fixes its heading (eq. 4.49).
  Eigen::Vector2d target;
  double target_var = 0.0;
  if (e.to_known) {
    target = {problem.units[m.to].pose[0], problem.units[m.to].pose[1]};
    target_var = known_cov(problem.units[m.to]).topLeftCorner<2, 2>().trace();
  } else {
    const int o = tracks_[static_cast<std::size_t>(e.to_track)].offset;
    target = x_.segment<2>(o);
    target_var = p_.block<2, 2>(o, o).trace();
  }
  const Eigen::Vector2d d = target - e.from_pose.head<2>();
  const double q = std::max(d.squaredNorm(), 1.0);
  Track& t = tracks_[static_cast<std::size_t>(e.from_track)];
  const int o = t.offset;
  x_(o + kPhi) = wrap_angle(std::atan2(d.y(), d.x()) - m.theta);
  p_.row(o + kPhi).setZero();
  p_.col(o + kPhi).setZero();
  p_.row(o + kOmega).setZero();
  p_.col(o + kOmega).setZero();
  // Conservative: the full position traces stand in for their lateral parts.
  p_(o + kPhi, o + kPhi) =
      m.sigma_theta * m.sigma_theta + (e.from_cov.topLeftCorner<2, 2>().trace() + target_var) / q;
  p_(o + kOmega, o + kOmega) = options_.initial_turn_sigma * options_.initial_turn_sigma;
  t.has_heading = true;
  placed_.push_back(t.key);
}

void Tracker::update_range_bearing(const swl_problem& problem, const swl_measurement& m, Ends& e) {
  // EKF update on (ρ, θ) over (x_i, y_i, φ_i, x_j, y_j).
  Eigen::Vector2d target;
  Eigen::Matrix2d target_cov = Eigen::Matrix2d::Zero();
  std::array<int, 2> to_idx = {-1, -1};
  if (e.to_known) {
    target = {problem.units[m.to].pose[0], problem.units[m.to].pose[1]};
    target_cov = known_cov(problem.units[m.to]).topLeftCorner<2, 2>();
  } else {
    const int o = tracks_[static_cast<std::size_t>(e.to_track)].offset;
    to_idx = {o + kX, o + kY};
    target = x_.segment<2>(o);
  }
  const Eigen::Vector2d d = target - e.from_pose.head<2>();
  const double q = std::max(d.squaredNorm(), 1e-12);
  const double r = std::sqrt(q);
  Eigen::Matrix<double, 2, 5> h;
  h << -d.x() / r, -d.y() / r, 0.0, d.x() / r, d.y() / r,  //
      d.y() / q, -d.x() / q, -1.0, -d.y() / q, d.x() / q;
  Eigen::Matrix2d s =
      Eigen::Vector2d(m.sigma_rho * m.sigma_rho, m.sigma_theta * m.sigma_theta).asDiagonal();
  if (e.from_known) s += h.leftCols<3>() * e.from_cov * h.leftCols<3>().transpose();
  if (e.to_known) s += h.rightCols<2>() * target_cov * h.rightCols<2>().transpose();
  // The tracked state entries the reading touches, and their columns of h.
  std::vector<int> idx;
  std::vector<int> col;
  for (int k = 0; k < 5; ++k) {
    const int i =
        k < 3 ? e.from_idx[static_cast<std::size_t>(k)] : to_idx[static_cast<std::size_t>(k - 3)];
    if (i >= 0) {
      idx.push_back(i);
      col.push_back(k);
    }
  }
  if (idx.empty()) {
    ++stats_.unusable;  // both ends known: nothing to estimate
    return;
  }
  const Eigen::MatrixXd hl = h(Eigen::all, col);
  const Eigen::MatrixXd pht = p_(Eigen::all, idx) * hl.transpose();  // n × 2
  s += hl * pht(idx, Eigen::all);
  const Eigen::Vector2d innovation(
      m.rho - r, wrap_angle(m.theta - (std::atan2(d.y(), d.x()) - e.from_pose.z())));
  const Eigen::Matrix2d s_inv = s.inverse();
  if (!gate(problem, m, e, innovation.dot(s_inv * innovation))) return;
  const Eigen::MatrixXd k = pht * s_inv;
  x_ += k * innovation;
  p_ -= k * s * k.transpose();
  p_ = 0.5 * (p_ + p_.transpose()).eval();
  for (const Track& t : tracks_) {
    if (t.unit) x_(t.offset + kPhi) = wrap_angle(x_(t.offset + kPhi));
  }
  if (e.to_track >= 0) tracks_[static_cast<std::size_t>(e.to_track)].rejections = 0;
  ++stats_.fused;
}

bool Tracker::gate(const swl_problem& problem, const swl_measurement& m, Ends& e, double d2) {
  if (d2 <= options_.gate) return true;
  // Rejections count against the measured node only. A unit's own readings of an anchor do
  // not clear them: one range and bearing leaves a unit a circle of (position, heading) pairs
  // around the anchor, so a unit that slid along it keeps fusing its own readings while every
  // anchor reading of it is gated (the swarm at seed 7: 30 in a row, 9 m off).
  ++stats_.gated;
  if (e.to_track >= 0 &&
      ++tracks_[static_cast<std::size_t>(e.to_track)].rejections >= options_.reinit_after) {
    // The measured node's track disagrees with everything seen lately: restart it here.
    remove_track(e.to_track);
    if (e.from_track >= 0) {
      e.from_track = find(node_key(problem, m.from));
      set_from_indices(e);
    }
    initialise_target(m, e);
    ++stats_.reinitialised;
  }
  return false;
}

swl_measurement Tracker::aged(const swl_measurement& m, double age) const {
  // What the motion model lets both ends move and turn in `age` seconds goes into the
  // reading's noise: position variance q·age³/3 + (v·age)² per end, v the model's typical
  // speed (the stationary spread sqrt(q·τ/2) with mean reversion), heading q_φ·age³/3.
  swl_measurement out = m;
  if (!(age > 0.0)) return out;
  const double q = options_.accel_noise;
  const double v = options_.velocity_tau_s > 0.0 ? std::sqrt(q * options_.velocity_tau_s / 2.0)
                                                 : options_.initial_speed_sigma;
  const double pos_var = q * age * age * age / 3.0 + v * v * age * age;
  const double head_var = options_.heading_noise * age * age * age / 3.0;
  out.sigma_rho = std::sqrt(m.sigma_rho * m.sigma_rho + 2.0 * pos_var);
  out.sigma_theta = std::sqrt(m.sigma_theta * m.sigma_theta +
                              2.0 * pos_var / std::max(m.rho * m.rho, 1.0) + head_var);
  return out;
}

void Tracker::keep(const swl_problem& problem, const swl_measurement& m) {
  if (!(options_.bootstrap_window_s > 0.0)) return;
  const double horizon = m.t - options_.bootstrap_window_s;
  std::erase_if(pending_, [&](const Pending& p) { return p.m.t < horizon; });
  constexpr std::size_t kMaxPending = 1024;  // a bound whatever the swarm does
  if (pending_.size() >= kMaxPending) pending_.erase(pending_.begin());
  pending_.push_back({node_key(problem, m.from), node_key(problem, m.to), m});
}

namespace {

// A placed node two_point() places a unit from: its position and covariance, and its state
// offset when it is tracked (its covariance then comes with the cross terms from p_).
struct Target {
  Eigen::Vector2d p;
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  int offset = -1;  // tracked: its state offset
};

using plugin_common::two_point_pose;

// ∂(x, y, φ)/∂z of two_point_pose() by central differences, the heading's wrapped.
Eigen::Matrix<double, 3, 8> two_point_jacobian(const Eigen::Matrix<double, 8, 1>& z) {
  Eigen::Matrix<double, 3, 8> j;
  const Eigen::Matrix<double, 8, 1> step =
      (Eigen::Matrix<double, 8, 1>() << 1e-2, 1e-6, 1e-2, 1e-6, 1e-2, 1e-2, 1e-2, 1e-2).finished();
  for (int c = 0; c < 8; ++c) {
    Eigen::Matrix<double, 8, 1> hi = z, lo = z;
    hi(c) += step(c);
    lo(c) -= step(c);
    Eigen::Vector3d d = two_point_pose(hi) - two_point_pose(lo);
    d.z() = wrap_angle(d.z());
    j.col(c) = d / (2.0 * step(c));
  }
  return j;
}

// The placed pose's covariance, first order through `j` in the readings `m`, `mb` and the
// targets, and its cross-covariance to the state `P` when a target is tracked.
Eigen::Matrix3d two_point_cov(const Eigen::Matrix<double, 3, 8>& j, const swl_measurement& m,
                              const swl_measurement& mb, const Target& a, const Target& b,
                              const Eigen::MatrixXd& P, Eigen::MatrixXd& cross) {
  const Eigen::Vector4d r(m.sigma_rho * m.sigma_rho, m.sigma_theta * m.sigma_theta,
                          mb.sigma_rho * mb.sigma_rho, mb.sigma_theta * mb.sigma_theta);
  Eigen::Matrix3d cov = j.leftCols<4>() * r.asDiagonal() * j.leftCols<4>().transpose();
  std::vector<int> idx;
  std::vector<int> col;
  const Target* ts[2] = {&a, &b};
  for (int e = 0; e < 2; ++e) {
    if (ts[e]->offset >= 0) {
      idx.insert(idx.end(), {ts[e]->offset + kX, ts[e]->offset + kY});
      col.insert(col.end(), {4 + 2 * e, 5 + 2 * e});
    } else {
      cov += j.middleCols<2>(4 + 2 * e) * ts[e]->cov * j.middleCols<2>(4 + 2 * e).transpose();
    }
  }
  if (!idx.empty()) {
    const Eigen::MatrixXd jt = j(Eigen::all, col);
    cov += jt * P(idx, idx) * jt.transpose();
    cross = jt * P(idx, Eigen::all);
  }
  return cov;
}

}  // namespace

// Places an untracked unit U from two of its own readings, `m` of node A now and a kept one
// of another node B, when both are placed: in U's frame the two readings are the points
// a = ρ_a(cos θ_a, sin θ_a) and b; the rigid motion taking (a, b) onto (A, B) is U's pose,
// φ = atan2(B − A) − atan2(b − a) and p = ((A − R a) + (B − R b))/2. This is the thesis's
// inter-calibration (eq. 3.5/3.6, a unit's pose from readings between placed ends) with two
// placed targets instead of one mutual pair. The covariance is first order in the readings
// and the targets' positions, with the cross-covariance to the targets' tracks.
bool Tracker::two_point(const swl_problem& problem, const swl_measurement& m) {
  if (!(options_.bootstrap_window_s > 0.0)) return false;
  const std::string from = node_key(problem, m.from);
  const std::string a_key = node_key(problem, m.to);
  auto target_of = [&](const std::string& key, std::uint32_t index, Target& t) {
    if (index < problem.unit_count && problem.units[index].known != 0) {
      t.p = {problem.units[index].pose[0], problem.units[index].pose[1]};
      t.cov = known_cov(problem.units[index]).topLeftCorner<2, 2>();
      return true;
    }
    const int k = find(key);
    if (k < 0) return false;
    t.offset = tracks_[static_cast<std::size_t>(k)].offset;
    t.p = x_.segment<2>(t.offset);
    t.cov = p_.block<2, 2>(t.offset, t.offset);
    return true;
  };
  Target a, b;
  if (!target_of(a_key, m.to, a)) return false;
  // The newest kept reading by U of another placed node.
  for (auto it = pending_.rbegin(); it != pending_.rend(); ++it) {
    if (it->from != from || it->to == a_key || m.t - it->m.t > options_.bootstrap_window_s)
      continue;
    const auto bi = index_.find(it->to);
    if (bi == index_.end() || !target_of(it->to, bi->second, b)) continue;
    const swl_measurement mb = aged(it->m, m.t - it->m.t);
    Eigen::Matrix<double, 8, 1> z;
    z << m.rho, m.theta, mb.rho, mb.theta, a.p.x(), a.p.y(), b.p.x(), b.p.y();
    const double baseline = std::hypot(mb.rho * std::cos(mb.theta) - m.rho * std::cos(m.theta),
                                       mb.rho * std::sin(mb.theta) - m.rho * std::sin(m.theta));
    constexpr double kMinBaselineMm = 500.0;  // shorter, and the heading is the targets' noise
    if (baseline < kMinBaselineMm) continue;
    // The two readings must agree with the targets' distance: a wrong identification, or a
    // unit that turned between them, fails here (3σ).
    const double len_var = m.sigma_rho * m.sigma_rho + mb.sigma_rho * mb.sigma_rho +
                           std::pow(m.rho * m.sigma_theta, 2) +
                           std::pow(mb.rho * mb.sigma_theta, 2) + a.cov.trace() + b.cov.trace();
    const double dl = (b.p - a.p).norm() - baseline;
    if (dl * dl > 9.0 * len_var) continue;
    const Eigen::Vector3d pose = two_point_pose(z);
    const Eigen::Matrix<double, 3, 8> j = two_point_jacobian(z);
    Eigen::MatrixXd cross;
    const Eigen::Matrix3d cov = two_point_cov(j, m, mb, a, b, p_, cross);
    pending_.erase(std::next(it).base());
    add_track(from, true, pose, cov, cross);
    ++stats_.bootstrapped;
    return true;
  }
  return false;
}

// Readings kept for lack of a placed end, fused now that `placed_` names units that have one:
// newest first, each with its noise grown by its age (aged()).
void Tracker::replay(const swl_problem& problem) {
  // Each round consumes the readings of the units placed in the round before; a reading that
  // is still unusable is kept again by process(). Bounded: a unit is placed at most once per
  // round and the rounds stop when nothing new is placed.
  for (int round = 0; round < 8 && !placed_.empty(); ++round) {
    const std::vector<std::string> placed = std::exchange(placed_, {});
    std::vector<Pending> mine;
    std::erase_if(pending_, [&](const Pending& p) {
      const bool hit = std::find(placed.begin(), placed.end(), p.from) != placed.end() ||
                       std::find(placed.begin(), placed.end(), p.to) != placed.end();
      if (hit) mine.push_back(p);
      return hit;
    });
    for (auto it = mine.rbegin(); it != mine.rend(); ++it) {
      const auto f = index_.find(it->from), t = index_.find(it->to);
      if (f == index_.end() || t == index_.end() || f->second >= problem.unit_count ||
          f->second == t->second)
        continue;  // gone from the problem
      swl_measurement m = aged(it->m, time_ - it->m.t);
      m.from = f->second;
      m.to = t->second;
      const auto before = stats_.fused;
      process(problem, m);
      if (stats_.fused > before) ++stats_.replayed;
    }
  }
  placed_.clear();
}

namespace {

// The measurements newer than `watermark` in time order (stable: ties keep the problem's
// order); the others are counted in `stale`.
std::vector<std::uint32_t> fresh_in_time_order(const swl_problem& problem, double watermark,
                                               std::uint64_t& stale) {
  std::vector<std::uint32_t> order;
  for (std::uint32_t k = 0; k < problem.measurement_count; ++k) {
    if (problem.measurements[k].t > watermark) {
      order.push_back(k);
    } else {
      ++stale;
    }
  }
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return problem.measurements[a].t < problem.measurements[b].t;
  });
  return order;
}

// A unit's answer: a known unit its given pose; a tracked one (state offset `o` ≥ 0) its
// state in `x`, `p`, with the heading when the track has one; else unresolved.
swl_unit_estimate unit_estimate(const swl_unit& u, int o, bool has_heading,
                                const Eigen::VectorXd& x, const Eigen::MatrixXd& p) {
  swl_unit_estimate e{};
  if (u.known != 0) {
    e.resolution = SWL_FULL_POSE;
    std::copy(u.pose, u.pose + 3, e.pose);
    std::copy(u.cov, u.cov + 9, e.cov);
    return e;
  }
  if (o < 0) return e;
  e.resolution = has_heading ? SWL_FULL_POSE : SWL_POSITION_ONLY;
  const std::array<int, 3> idx = {o + kX, o + kY, o + kPhi};
  const int n = has_heading ? 3 : 2;
  for (int r = 0; r < n; ++r) {
    e.pose[r] = x(idx[static_cast<std::size_t>(r)]);
    for (int c = 0; c < n; ++c)
      e.cov[r * 3 + c] = p(idx[static_cast<std::size_t>(r)], idx[static_cast<std::size_t>(c)]);
  }
  return e;
}

// A landmark's answer: its tracked position (state offset `o` ≥ 0), else unresolved.
swl_landmark_estimate landmark_estimate(int o, const Eigen::VectorXd& x, const Eigen::MatrixXd& p) {
  swl_landmark_estimate e{};
  if (o < 0) return e;
  e.resolution = SWL_POSITION_ONLY;
  e.position[0] = x(o + kX);
  e.position[1] = x(o + kY);
  e.cov[0] = p(o + kX, o + kX);
  e.cov[1] = p(o + kX, o + kY);
  e.cov[2] = p(o + kY, o + kX);
  e.cov[3] = p(o + kY, o + kY);
  return e;
}

}  // namespace

bool Tracker::solve(const swl_problem& problem, swl_solution& out, std::string& error) {
  if (!plugin_common::validate_problem(problem, error)) return false;
  if ((problem.unit_count > 0 && out.units == nullptr) ||
      (problem.landmark_count > 0 && out.landmarks == nullptr)) {
    error = "solution arrays are NULL";
    return false;
  }
  index_.clear();
  for (std::uint32_t i = 0; i < problem.unit_count + problem.landmark_count; ++i)
    index_[node_key(problem, i)] = i;
  // A unit known in this problem is an anchor now, not a track.
  for (std::uint32_t i = 0; i < problem.unit_count; ++i) {
    if (problem.units[i].known == 0) continue;
    const int t = find(node_key(problem, i));
    if (t >= 0) remove_track(t);
  }
  const std::vector<std::uint32_t> order = fresh_in_time_order(problem, watermark_, stats_.stale);
  double newest = watermark_;
  for (std::uint32_t k : order) {
    const swl_measurement& m = problem.measurements[k];
    if (m.t > time_ || !std::isfinite(time_)) predict(m.t);
    process(problem, m);
    if (!placed_.empty()) replay(problem);
    newest = std::max(newest, m.t);
  }
  watermark_ = newest;
  if (options_.drop_sigma_mm > 0.0) {
    for (int i = static_cast<int>(tracks_.size()) - 1; i >= 0; --i) {
      const int o = tracks_[static_cast<std::size_t>(i)].offset;
      if (std::sqrt(p_(o + kX, o + kX) + p_(o + kY, o + kY)) > options_.drop_sigma_mm) {
        remove_track(i);
        ++stats_.dropped;
      }
    }
  }

  Eigen::VectorXd x = x_;
  Eigen::MatrixXd p = p_;
  if (std::isfinite(time_)) advance(problem.t - time_, x, p);
  for (std::uint32_t i = 0; i < problem.unit_count; ++i) {
    const swl_unit& u = problem.units[i];
    const int t = u.known != 0 ? -1 : find(node_key(problem, i));
    const Track* track = t < 0 ? nullptr : &tracks_[static_cast<std::size_t>(t)];
    out.units[i] = unit_estimate(u, track ? track->offset : -1, track && track->has_heading, x, p);
  }
  for (std::uint32_t i = 0; i < problem.landmark_count; ++i) {
    const int t = find(node_key(problem, problem.unit_count + i));
    out.landmarks[i] =
        landmark_estimate(t < 0 ? -1 : tracks_[static_cast<std::size_t>(t)].offset, x, p);
  }
  return true;
}

}  // namespace swarmloc::tracker
