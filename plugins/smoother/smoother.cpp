#include "smoother.hpp"

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <unordered_set>
#include <utility>

#include "json_params.hpp"
#include "problem_check.hpp"
#include "selected_inverse.hpp"
#include "swarmloc/geometry/angle.hpp"
#include "two_point.hpp"

namespace swarmloc::smoother {
namespace {

using geometry::kPi;
// Angles live in [-π, π) (thesis §4.3); every heading residual is wrapped.
using geometry::wrap_angle;
using plugin_common::Ldlt;
using plugin_common::SparseMatrix;

constexpr int kX = 0;
constexpr int kY = 1;
constexpr int kPhi = 2;
constexpr int kV = 3;
// Below zero speed costs (v / kReverseSigma)² with Options::forward_only.
constexpr double kReverseSigma = 10.0;
// A chain's first state: a position prior this vague (mm) only keeps H invertible.
constexpr double kHeadPositionSigma = 1e4;
// Two readings placing an unplaced unit: at most this far apart in time (s), and at least
// this far apart in the unit's frame (mm): shorter, and the heading is the targets' noise.
constexpr double kTwoPointMaxAgeS = 2.0;
constexpr double kTwoPointMinBaselineMm = 500.0;

int dim(const Smoother::Node& n) {
  if (n.fixed) return 0;
  return n.kind == Smoother::Kind::kUnit ? 4 : n.kind == Smoother::Kind::kAnchor ? 3 : 2;
}

bool is_heading(const Smoother::Node& n, int component) {
  return component == kPhi && n.kind != Smoother::Kind::kLandmark;
}

std::string reading_key(const std::string& from, const std::string& to, const swl_measurement& m) {
  std::string k = from + '\x1f' + to + '\x1f';
  for (double v : {m.t, m.rho, m.theta}) {
    char bytes[sizeof(double)];
    std::memcpy(bytes, &v, sizeof v);
    k.append(bytes, sizeof bytes);
  }
  return k;
}

Eigen::Vector2d heading_vector(double phi) {
  return {std::cos(phi), std::sin(phi)};
}

// A unit's pose at fraction alpha of the way from state a to state b: the position linearly,
// the heading the shorter way round (the model of the reading factors between grid states).
Eigen::Vector3d interpolate(const Smoother::State& a, const Smoother::State& b, double alpha) {
  Eigen::Vector3d pose;
  pose.head<2>() = a.x.head<2>() + alpha * (b.x.head<2>() - a.x.head<2>());
  pose.z() = wrap_angle(a.x(kPhi) + alpha * wrap_angle(b.x(kPhi) - a.x(kPhi)));
  return pose;
}

}  // namespace

bool parse_options(const char* params_json, Options& options, std::string& error) {
  options = Options{};
  nlohmann::json j;
  if (!plugin_common::params_object(params_json, j, error)) return false;
  for (const auto& [key, value] : j.items()) {
    double* positive = key == "window_s"              ? &options.window_s
                       : key == "state_interval_s"    ? &options.state_interval_s
                       : key == "speed_noise"         ? &options.speed_noise
                       : key == "heading_noise"       ? &options.heading_noise
                       : key == "along_noise"         ? &options.along_noise
                       : key == "lateral_noise"       ? &options.lateral_noise
                       : key == "initial_speed_sigma" ? &options.initial_speed_sigma
                       : key == "loss_scale"          ? &options.loss_scale
                       : key == "gate"                ? &options.gate
                       : key == "reseed_heading_rad"  ? &options.reseed_heading_rad
                                                      : nullptr;
    if (positive != nullptr) {
      if (!plugin_common::positive_number(value, *positive)) {
        error = "params." + key + ": expected a finite number > 0";
        return false;
      }
      continue;
    }
    double* optional = key == "gate_slack_mm"   ? &options.gate_slack_mm
                       : key == "drop_sigma_mm" ? &options.drop_sigma_mm
                       : key == "reinit_span_s" ? &options.reinit_span_s
                                                : nullptr;
    if (optional != nullptr) {
      if (!plugin_common::nonnegative_number(value, *optional)) {
        error = "params." + key + ": expected a finite number >= 0";
        return false;
      }
      continue;
    }
    if (key == "loss") {
      if (!value.is_string() ||
          !plugin_common::parse_loss(value.get<std::string>(), options.loss)) {
        error = "params.loss: expected \"none\", \"huber\" or \"cauchy\"";
        return false;
      }
    } else if (key == "forward_only") {
      if (!plugin_common::boolean_param(key, value, options.forward_only, error)) return false;
    } else if (key == "max_iterations") {
      if (!plugin_common::integer_param(key, value, 1, 1000, options.max_iterations, error))
        return false;
    } else if (key == "reinit_after") {
      if (!plugin_common::integer_param(key, value, 0, 1000000, options.reinit_after, error))
        return false;
    } else {
      error = "params." + key + ": unknown parameter (known: window_s, state_interval_s, " +
              "speed_noise, heading_noise, along_noise, lateral_noise, initial_speed_sigma, " +
              "forward_only, loss, loss_scale, gate, gate_slack_mm, max_iterations, " +
              "reseed_heading_rad, drop_sigma_mm, reinit_after, reinit_span_s)";
      return false;
    }
  }
  return true;
}

// One solve's least-squares problem over the live states: numbering, linearization of every
// factor into H (lower triangle) and b = Jᵀ W e, Levenberg-Marquardt, covariances and the
// Schur complement that marginalizes the states leaving the window.
class Solver {
 public:
  explicit Solver(Smoother& s) : s_(s), o_(s.options_) {
    for (auto& [key, node] : s_.nodes_) {
      for (std::size_t i = 0; i < node.states.size(); ++i)
        where_[node.states[i].id] = {&node, static_cast<int>(i)};
    }
  }

  // Variables of every live state (`only` = nullptr), or of the states touched by factors
  // that touch `only` (marginalization), those in `only` first.
  int number(const std::unordered_set<std::uint64_t>* only) {
    for (auto& [key, node] : s_.nodes_)
      for (auto& st : node.states) st.var = -1;
    int n = 0;
    auto give = [&](std::uint64_t id) {
      auto [node, i] = where_.at(id);
      Smoother::State& st = node->states[static_cast<std::size_t>(i)];
      if (st.var >= 0 || dim(*node) == 0) return;
      st.var = n;
      n += dim(*node);
    };
    if (only == nullptr) {
      for (auto& [key, node] : s_.nodes_)
        for (auto& st : node.states) give(st.id);
    } else {
      for (auto& [key, node] : s_.nodes_)
        for (auto& st : node.states)
          if (only->count(st.id)) give(st.id);
      marg_size_ = n;
      for_each_factor_state(only, give);
    }
    size_ = n;
    return n;
  }

  // Linearizes (when `linearize`) and returns the cost Σρ(whitened residual) + prior terms of
  // the factors selected by `only` (nullptr: all).
  double evaluate(bool linearize, const std::unordered_set<std::uint64_t>* only) {
    triplets_.clear();
    b_ = Eigen::VectorXd::Zero(size_);
    cost_ = 0.0;
    lin_ = linearize;
    if (linearize) {
      // Every state's own block and the diagonal, so that the selected inverse can read them.
      for (auto& [key, node] : s_.nodes_)
        for (auto& st : node.states) {
          if (st.var < 0) continue;
          for (int r = 0; r < dim(node); ++r)
            for (int c = 0; c <= r; ++c) triplets_.emplace_back(st.var + r, st.var + c, 0.0);
        }
    }
    for (Smoother::Reading& r : s_.readings_) {
      if (!r.placed() || r.rejected) continue;
      if (only && !r.touches(*only)) continue;
      reading_factor(r, nullptr);
    }
    for (auto& [key, node] : s_.nodes_) {
      if (!only && node.kind == Smoother::Kind::kAnchor && !node.fixed) anchor_factor(node);
      for (std::size_t i = 0; i < node.states.size(); ++i) {
        Smoother::State& a = node.states[i];
        if (node.kind == Smoother::Kind::kUnit && i + 1 < node.states.size()) {
          Smoother::State& b = node.states[i + 1];
          if (!only || only->count(a.id) || only->count(b.id)) motion_factor(node, a, b);
        }
        if (only && !only->count(a.id)) continue;
        if (a.head_prior) head_factor(node, a);
        if (node.kind == Smoother::Kind::kUnit && o_.forward_only && a.x(kV) < 0.0) {
          std::array<int, 1> idx = {a.var + kV};
          Eigen::Matrix<double, 1, 1> j, e;
          j(0, 0) = 1.0;
          e(0) = -a.x(kV);
          cost_ += e(0) * e(0) / (kReverseSigma * kReverseSigma);
          add<1, 1>(idx, j, e,
                    Eigen::Matrix<double, 1, 1>::Constant(1.0 / (kReverseSigma * kReverseSigma)));
        }
      }
    }
    prior_factor();
    return cost_;
  }

  // Levenberg-Marquardt from the current states, with the gate applied after the first steps.
  bool minimise(std::string& error) {
    if (size_ == 0) return true;
    double cost = evaluate(true, nullptr);
    SparseMatrix h = assemble();
    Ldlt solver;
    solver.analyzePattern(h);
    double lambda = 1e-6;
    for (int it = 0; it < o_.max_iterations; ++it) {
      ++s_.stats_.iterations;
      if (it == 1 || it == 3) {
        if (gate()) {  // readings left or rejoined: another pattern
          cost = evaluate(true, nullptr);
          h = assemble();
          solver.analyzePattern(h);
        }
      }
      SparseMatrix damped = h;
      for (int k = 0; k < damped.outerSize(); ++k)
        for (SparseMatrix::InnerIterator e(damped, k); e; ++e)
          if (e.row() == e.col()) e.valueRef() += lambda * std::max(e.value(), 1e-9);
      solver.factorize(damped);
      if (solver.info() != Eigen::Success || (solver.vectorD().array() <= 0.0).any()) {
        lambda *= 10.0;
        if (lambda > 1e12) return error = "the window's information matrix is singular", false;
        continue;
      }
      const Eigen::VectorXd step = solver.solve(b_);
      const std::vector<Eigen::Vector4d> saved = snapshot();
      apply(step);
      const double trial = evaluate(false, nullptr);
      if (trial <= cost) {
        lambda = std::max(lambda / 10.0, 1e-9);
        const double gain = cost - trial;
        cost = evaluate(true, nullptr);
        h = assemble();
        double whitened = 0.0;
        for (int k = 0; k < h.outerSize(); ++k)
          for (SparseMatrix::InnerIterator e(h, k); e; ++e)
            if (e.row() == e.col())
              whitened = std::max(whitened, std::abs(step(e.row())) * std::sqrt(e.value()));
        if (whitened < 1e-2 || gain <= 1e-6 * (1.0 + cost)) break;
      } else {
        restore(saved);
        lambda *= 10.0;
        if (lambda > 1e12) break;  // no step improves: the current states stand
      }
    }
    evaluate(true, nullptr);
    h_ = assemble();
    return true;
  }

  // Marginal covariances of the states the output reads (each unit's newest, the landmarks):
  // a selected inverse of H at the solution over the factor's last columns alone, with those
  // states eliminated last (AMD order for the rest).
  bool covariances() {
    if (size_ == 0) return false;
    std::vector<char> out(static_cast<std::size_t>(size_), 0);
    for (const auto& [key, node] : s_.nodes_) {
      if (node.kind == Smoother::Kind::kAnchor || node.states.empty()) continue;
      const Smoother::State& st = node.states.back();
      for (int c = 0; c < dim(node); ++c) out[static_cast<std::size_t>(st.var + c)] = 1;
    }
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> amd;  // new → old
    Eigen::AMDOrdering<int>()(h_, amd);
    std::vector<int> order;  // elimination order, old indices
    order.reserve(static_cast<std::size_t>(size_));
    for (char last : {0, 1})
      for (int k = 0; k < size_; ++k)
        if (out[static_cast<std::size_t>(amd.indices()(k))] == last)
          order.push_back(amd.indices()(k));
    std::vector<int> perm(static_cast<std::size_t>(size_));  // old → new
    for (int k = 0; k < size_; ++k)
      perm[static_cast<std::size_t>(order[static_cast<std::size_t>(k)])] = k;
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> p(size_);
    for (int i = 0; i < size_; ++i) p.indices()(i) = perm[static_cast<std::size_t>(i)];
    SparseMatrix hp(size_, size_);
    hp.selfadjointView<Eigen::Lower>() = h_.selfadjointView<Eigen::Lower>().twistedBy(p);
    plugin_common::NaturalLdlt ldlt;
    ldlt.compute(hp);
    const auto tail = static_cast<int>(std::count(out.begin(), out.end(), 1));
    return ldlt.info() == Eigen::Success &&
           inverse_.compute_tail(ldlt, std::move(perm), size_ - tail);
  }
  [[nodiscard]] double cov(int a, int b) const { return inverse_.at(a, b); }

  // Replaces the states in `m` and every factor touching them by one Gaussian prior on the
  // states they touch (the Schur complement of H at the solution): what they knew stays.
  void marginalize(const std::unordered_set<std::uint64_t>& m) {
    const int n = number(&m);
    evaluate(true, &m);
    const SparseMatrix a = assemble();
    const int nm = marg_size_;
    const int nb = n - nm;
    const Eigen::MatrixXd full = Eigen::MatrixXd(SparseMatrix(a.selfadjointView<Eigen::Lower>()));
    Eigen::MatrixXd s = full.bottomRightCorner(nb, nb);
    Eigen::VectorXd g = b_.tail(nb);
    if (nm > 0) {
      const SparseMatrix amm = a.topLeftCorner(nm, nm);
      Ldlt ldlt;
      ldlt.compute(amm);
      const Eigen::MatrixXd amb = full.topRightCorner(nm, nb);
      const Eigen::MatrixXd x = ldlt.solve(amb);
      const Eigen::VectorXd y = ldlt.solve(Eigen::VectorXd(b_.head(nm)));
      s -= amb.transpose() * x;
      g -= amb.transpose() * y;
    }
    Smoother::Prior prior;
    prior.h = 0.5 * (s + s.transpose());
    prior.g = g;
    prior.x0 = Eigen::VectorXd::Zero(nb);
    prior.vars.resize(static_cast<std::size_t>(nb));
    for (auto& [key, node] : s_.nodes_)
      for (auto& st : node.states) {
        if (st.var < nm) continue;
        for (int c = 0; c < dim(node); ++c) {
          prior.vars[static_cast<std::size_t>(st.var - nm + c)] = {st.id, c};
          prior.x0(st.var - nm + c) = st.x(c);
        }
      }
    s_.prior_ = std::move(prior);
  }

 private:
  template <class F>
  void for_each_factor_state(const std::unordered_set<std::uint64_t>* only, F&& f) {
    for (const Smoother::Reading& r : s_.readings_) {
      if (r.placed() && !r.rejected && r.touches(*only)) r.each_state(f);
    }
    for (auto& [key, node] : s_.nodes_) {
      if (node.kind != Smoother::Kind::kUnit) continue;
      for (std::size_t i = 0; i + 1 < node.states.size(); ++i) {
        if (only->count(node.states[i].id) || only->count(node.states[i + 1].id)) {
          f(node.states[i].id);
          f(node.states[i + 1].id);
        }
      }
    }
    for (const auto& v : s_.prior_.vars) f(v.state);
  }

  Smoother::State& state(std::uint64_t id) {
    auto [node, i] = where_.at(id);
    return node->states[static_cast<std::size_t>(i)];
  }
  Smoother::Node& node_of(std::uint64_t id) { return *where_.at(id).first; }

  // Adds a factor of K residual rows over M variables (index -1: fixed): e = z − h(x), J = ∂h/∂x,
  // info the rows' weights (robust weight / σ²).
  template <int K, int M>
  void add(const std::array<int, M>& idx, const Eigen::Matrix<double, K, M>& j,
           const Eigen::Matrix<double, K, 1>& e, const Eigen::Matrix<double, K, 1>& info) {
    if (!lin_) return;
    const Eigen::Matrix<double, M, M> h = j.transpose() * info.asDiagonal() * j;
    const Eigen::Matrix<double, M, 1> g = j.transpose() * info.cwiseProduct(e);
    for (int a = 0; a < M; ++a) {
      if (idx[static_cast<std::size_t>(a)] < 0) continue;
      b_(idx[static_cast<std::size_t>(a)]) += g(a);
      for (int c = 0; c < M; ++c) {
        const int ra = idx[static_cast<std::size_t>(a)], rc = idx[static_cast<std::size_t>(c)];
        if (rc < 0 || rc > ra) continue;
        triplets_.emplace_back(ra, rc, h(a, c));
      }
    }
  }

 public:
  // A reading's end at its time: the pose interpolated linearly between its two states (the
  // heading along the shorter way round), and for each of the two states the weight of its
  // x, y, φ in that pose and their variables (-1: fixed, or no second state).
  struct EndPose {
    Eigen::Vector3d pose;
    std::array<double, 2> w{};
    std::array<int, 2> var{-1, -1};
  };
  EndPose end_pose(const Smoother::End& at) {
    EndPose p;
    const Smoother::State& a = state(at.s0);
    const bool fixed = node_of(at.s0).fixed;
    p.pose = a.x.head<3>();
    p.w = {1.0 - at.alpha, at.alpha};
    p.var[0] = fixed ? -1 : a.var;
    if (at.s1 != 0) {
      const Smoother::State& b = state(at.s1);
      p.pose = interpolate(a, b, at.alpha);
      p.var[1] = b.var;
    }
    return p;
  }

  // Range-bearing reading (eqs. 4.35/4.49): ρ = |p_to − p_from|, θ = atan2(p_to − p_from) − φ_from,
  // each end's pose interpolated between its states at the reading's time.
  // With `gate_d2` set, only the squared whitened residual with the gate's slack is computed.
  void reading_factor(const Smoother::Reading& r, double* gate_d2) {
    const EndPose a = end_pose(r.from_at);
    const EndPose b = end_pose(r.to_at);
    const Eigen::Vector2d d = b.pose.head<2>() - a.pose.head<2>();
    const double q = std::max(d.squaredNorm(), 1e-6);
    const double rho = std::sqrt(q);
    const swl_measurement& m = r.m;
    const Eigen::Vector2d e(m.rho - rho,
                            wrap_angle(m.theta - (std::atan2(d.y(), d.x()) - a.pose.z())));
    if (gate_d2 != nullptr) {
      const double slack = o_.gate_slack_mm * o_.gate_slack_mm;
      *gate_d2 = e(0) * e(0) / (m.sigma_rho * m.sigma_rho + slack) +
                 e(1) * e(1) / (m.sigma_theta * m.sigma_theta + slack / std::max(q, 1.0));
      return;
    }
    const double k = o_.loss_scale;
    const Eigen::Vector2d w(e(0) / m.sigma_rho, e(1) / m.sigma_theta);
    cost_ +=
        plugin_common::robust_cost(o_.loss, k, w(0)) + plugin_common::robust_cost(o_.loss, k, w(1));
    if (!lin_) return;
    const Eigen::Vector2d info(
        plugin_common::robust_weight(o_.loss, k, w(0)) / (m.sigma_rho * m.sigma_rho),
        plugin_common::robust_weight(o_.loss, k, w(1)) / (m.sigma_theta * m.sigma_theta));
    // ∂h/∂(x, y, φ) of the measuring end and ∂h/∂(x, y) of the target, spread over each end's
    // two states by their interpolation weights.
    Eigen::Matrix<double, 2, 3> jf;
    jf << -d.x() / rho, -d.y() / rho, 0.0,  //
        d.y() / q, -d.x() / q, -1.0;
    Eigen::Matrix2d jt;
    jt << d.x() / rho, d.y() / rho,  //
        -d.y() / q, d.x() / q;
    std::array<int, 10> idx{};
    Eigen::Matrix<double, 2, 10> j;
    for (int s = 0; s < 2; ++s) {
      const auto si = static_cast<std::size_t>(s);
      for (int c = 0; c < 3; ++c)
        idx[si * 3 + static_cast<std::size_t>(c)] = a.var[si] < 0 ? -1 : a.var[si] + c;
      for (int c = 0; c < 2; ++c)
        idx[6 + si * 2 + static_cast<std::size_t>(c)] = b.var[si] < 0 ? -1 : b.var[si] + c;
      j.block<2, 3>(0, 3 * s) = a.w[si] * jf;
      j.block<2, 2>(0, 6 + 2 * s) = b.w[si] * jt;
    }
    add<2, 10>(idx, j, e, info);
  }

 private:
  // Motion between consecutive states a → b of a differential-drive unit, dt apart: it moved
  // v̄·dt along its mean heading φ̄ and nothing sideways; heading and speed random walks.
  //   h_along = c·Δx + s·Δy − v̄·dt,  h_lateral = −s·Δx + c·Δy,  h_φ = φb − φa,  h_v = vb − va.
  void motion_factor(const Smoother::Node&, const Smoother::State& a, const Smoother::State& b) {
    const double dt = std::max(b.t - a.t, 1e-3);
    const double dphi = wrap_angle(b.x(kPhi) - a.x(kPhi));
    const double phi = a.x(kPhi) + 0.5 * dphi;
    const double c = std::cos(phi), s = std::sin(phi);
    const double dx = b.x(kX) - a.x(kX), dy = b.x(kY) - a.x(kY);
    const double vbar = 0.5 * (a.x(kV) + b.x(kV));
    const double along = c * dx + s * dy - vbar * dt;
    const double lateral = -s * dx + c * dy;
    const Eigen::Vector4d e(-along, -lateral, -dphi, -(b.x(kV) - a.x(kV)));
    const Eigen::Vector4d var(o_.along_noise * dt + 1.0, o_.lateral_noise * dt + 1.0,
                              o_.heading_noise * dt + 1e-8, o_.speed_noise * dt + 1e-2);
    cost_ += e.cwiseProduct(e).cwiseQuotient(var).sum();
    if (!lin_) return;
    const std::array<int, 8> idx = {a.var + kX, a.var + kY, a.var + kPhi, a.var + kV,
                                    b.var + kX, b.var + kY, b.var + kPhi, b.var + kV};
    const double dl_dphi = 0.5 * lateral;             // ∂h_along/∂φ̄ = h_lateral, split a/b
    const double dn_dphi = 0.5 * (-c * dx - s * dy);  // ∂h_lateral/∂φ̄
    Eigen::Matrix<double, 4, 8> j;
    j << -c, -s, dl_dphi, -0.5 * dt, c, s, dl_dphi, -0.5 * dt,  //
        s, -c, dn_dphi, 0.0, -s, c, dn_dphi, 0.0,               //
        0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0,                //
        0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0;
    add<4, 8>(idx, j, e, var.cwiseInverse());
  }

  // Weak priors on a chain's first state: where nothing else has fixed them, its speed is
  // near 0, its heading anything (σ = π while no reading of its own fixed it) and its position
  // metres vague; they only keep H invertible.
  void head_factor(const Smoother::Node& node, const Smoother::State& a) {
    if (a.var < 0) return;
    if (node.kind == Smoother::Kind::kLandmark) {
      const std::array<int, 2> idx = {a.var + kX, a.var + kY};
      const Eigen::Vector2d info =
          Eigen::Vector2d::Constant(1.0 / (kHeadPositionSigma * kHeadPositionSigma));
      add<2, 2>(idx, Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero(), info);
      return;
    }
    const std::array<int, 4> idx = {a.var + kX, a.var + kY, a.var + kPhi, a.var + kV};
    const double sv = o_.initial_speed_sigma;
    const Eigen::Vector4d info(1.0 / (kHeadPositionSigma * kHeadPositionSigma),
                               1.0 / (kHeadPositionSigma * kHeadPositionSigma), 1.0 / (kPi * kPi),
                               1.0 / (sv * sv));
    const Eigen::Vector4d e(0.0, 0.0, 0.0, -a.x(kV));
    cost_ += e(3) * e(3) * info(3);
    add<4, 4>(idx, Eigen::Matrix4d::Identity(), e, info);
  }

  // A known unit's given pose with its covariance (a variable only when the covariance is not
  // zero; thesis §3.1 anchors).
  void anchor_factor(const Smoother::Node& node) {
    const Smoother::State& a = node.states.front();
    if (a.var < 0) return;
    const Eigen::Vector3d e(node.prior_mean.x() - a.x(kX), node.prior_mean.y() - a.x(kY),
                            wrap_angle(node.prior_mean.z() - a.x(kPhi)));
    cost_ += e.dot(node.prior_information * e);
    if (!lin_) return;
    for (int r = 0; r < 3; ++r) {
      b_(a.var + r) += (node.prior_information * e)(r);
      for (int c = 0; c <= r; ++c)
        triplets_.emplace_back(a.var + r, a.var + c, node.prior_information(r, c));
    }
  }

  // The marginalization prior ½δᵀHδ − gᵀδ, δ = x − x0 (headings wrapped).
  void prior_factor() {
    const auto& p = s_.prior_;
    const int n = static_cast<int>(p.vars.size());
    if (n == 0) return;
    Eigen::VectorXd delta(n);
    std::vector<int> idx(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const auto& v = p.vars[static_cast<std::size_t>(i)];
      const Smoother::State& st = state(v.state);
      const double d = st.x(v.component) - p.x0(i);
      delta(i) = is_heading(node_of(v.state), v.component) ? wrap_angle(d) : d;
      idx[static_cast<std::size_t>(i)] = st.var < 0 ? -1 : st.var + v.component;
    }
    const Eigen::VectorXd hd = p.h * delta;
    cost_ += delta.dot(hd) - 2.0 * p.g.dot(delta);
    if (!lin_) return;
    const Eigen::VectorXd rhs = p.g - hd;
    for (int a = 0; a < n; ++a) {
      const int ra = idx[static_cast<std::size_t>(a)];
      if (ra < 0) continue;
      b_(ra) += rhs(a);
      for (int c = 0; c < n; ++c) {
        const int rc = idx[static_cast<std::size_t>(c)];
        if (rc < 0 || rc > ra) continue;
        triplets_.emplace_back(ra, rc, p.h(a, c));
      }
    }
  }

  // Rejects, for this solve, the readings whose residual fails the gate; true if any changed.
  bool gate() {
    bool changed = false;
    for (Smoother::Reading& r : s_.readings_) {
      if (!r.placed()) continue;
      double d2 = 0.0;
      reading_factor(r, &d2);
      const bool reject = !(d2 <= o_.gate);
      if (reject != r.rejected) changed = true;
      r.rejected = reject;
    }
    return changed;
  }

  SparseMatrix assemble() {
    SparseMatrix h(size_, size_);
    h.setFromTriplets(triplets_.begin(), triplets_.end());
    return h;
  }

  std::vector<Eigen::Vector4d> snapshot() const {
    std::vector<Eigen::Vector4d> x;
    for (const auto& [key, node] : s_.nodes_)
      for (const auto& st : node.states) x.push_back(st.x);
    return x;
  }
  void restore(const std::vector<Eigen::Vector4d>& x) {
    std::size_t i = 0;
    for (auto& [key, node] : s_.nodes_)
      for (auto& st : node.states) st.x = x[i++];
  }
  void apply(const Eigen::VectorXd& step) {
    for (auto& [key, node] : s_.nodes_)
      for (auto& st : node.states) {
        if (st.var < 0) continue;
        for (int c = 0; c < dim(node); ++c) st.x(c) += step(st.var + c);
        if (node.kind != Smoother::Kind::kLandmark) st.x(kPhi) = wrap_angle(st.x(kPhi));
      }
  }

  Smoother& s_;
  const Options& o_;
  std::unordered_map<std::uint64_t, std::pair<Smoother::Node*, int>> where_;
  std::vector<Eigen::Triplet<double, int>> triplets_;
  Eigen::VectorXd b_;
  SparseMatrix h_;
  plugin_common::SelectedInverse inverse_;
  double cost_ = 0.0;
  bool lin_ = false;
  int size_ = 0;
  int marg_size_ = 0;
};

void Smoother::reset() {
  nodes_.clear();
  readings_.clear();
  seen_.clear();
  prior_ = Prior{};
  horizon_ = -std::numeric_limits<double>::infinity();
}

// Known units are anchors: a fixed pose, or a variable with the given covariance as its prior.
// A unit that changed between known and unknown (or between exact and uncertain) invalidates
// what the window learnt through it: the smoother starts afresh. False on a bad covariance.
bool Smoother::sync_known_units(const swl_problem& problem) {
  for (std::uint32_t i = 0; i < problem.unit_count; ++i) {
    const swl_unit& u = problem.units[i];
    const std::string key = plugin_common::node_key(problem, i);
    auto it = nodes_.find(key);
    if (u.known == 0) {
      if (it != nodes_.end() && it->second.kind == Kind::kAnchor) reset();
      continue;
    }
    const Eigen::Matrix3d cov =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(u.cov);
    const bool fixed = cov.isZero(0.0);
    if (it != nodes_.end() && (it->second.kind != Kind::kAnchor || it->second.fixed != fixed)) {
      reset();
      it = nodes_.end();
    }
    Node& n = it != nodes_.end() ? it->second : nodes_[key];
    if (n.states.empty()) n.states.push_back({next_id_++, 0.0, Eigen::Vector4d::Zero(), -1, false});
    n.kind = Kind::kAnchor;
    n.fixed = fixed;
    n.has_heading = true;
    n.prior_mean = {u.pose[0], u.pose[1], wrap_angle(u.pose[2])};
    if (fixed) {
      n.states.front().x.head<3>() = n.prior_mean;
      continue;
    }
    // A zero variance next to non-zero ones is "exact in that direction" (as in `joint`).
    const Eigen::LLT<Eigen::Matrix3d> llt(
        cov + Eigen::Vector3d(1e-6, 1e-6, 1e-12).asDiagonal().toDenseMatrix());
    if (llt.info() != Eigen::Success) return false;
    n.prior_information = llt.solve(Eigen::Matrix3d::Identity());
    if (it == nodes_.end() || n.states.front().x.head<3>().isZero(0.0))
      n.states.front().x.head<3>() = n.prior_mean;
  }
  return true;
}

void Smoother::take_in(const swl_problem& problem) {
  std::vector<Reading> fresh;
  for (std::uint32_t k = 0; k < problem.measurement_count; ++k) {
    const swl_measurement& m = problem.measurements[k];
    // Older than the marginalized horizon, or between a unit's state that left the window and
    // the next: what it would have told is no longer in a variable.
    if (grid_floor(m.t) < horizon_) {
      ++stats_.stale;
      continue;
    }
    Reading r;
    r.from = plugin_common::node_key(problem, m.from);
    r.to = plugin_common::node_key(problem, m.to);
    r.m = m;
    if (!seen_.emplace(reading_key(r.from, r.to, m), m.t).second) {
      ++stats_.duplicates;
      continue;
    }
    ++stats_.measurements;
    fresh.push_back(std::move(r));
  }
  std::stable_sort(fresh.begin(), fresh.end(),
                   [](const Reading& a, const Reading& b) { return a.m.t < b.m.t; });
  for (Reading& r : fresh) readings_.push_back(std::move(r));
}

bool Smoother::pose_at(const std::string& key, double t, Eigen::Vector3d& pose) const {
  const auto it = nodes_.find(key);
  if (it == nodes_.end() || it->second.states.empty()) return false;
  const Node& n = it->second;
  if (n.kind != Kind::kUnit) {
    pose = n.states.front().x.head<3>();
    if (n.kind == Kind::kLandmark) pose.z() = 0.0;
    return true;
  }
  // Between two states: interpolated as the reading factor does; else the state nearest in
  // time, moved along its heading at its speed.
  const auto later = std::lower_bound(n.states.begin(), n.states.end(), t,
                                      [](const State& s, double v) { return s.t < v; });
  if (later != n.states.begin() && later != n.states.end() && later->t > std::prev(later)->t) {
    const State& a = *std::prev(later);
    pose = interpolate(a, *later, (t - a.t) / (later->t - a.t));
    return true;
  }
  const State* s = later == n.states.end() ? &n.states.back() : &*later;
  if (later != n.states.begin() &&
      (later == n.states.end() || t - std::prev(later)->t < later->t - t))
    s = &*std::prev(later);
  const double dt = t - s->t;
  pose.head<2>() = s->x.head<2>() + s->x(kV) * dt * heading_vector(s->x(kPhi));
  pose.z() = s->x(kPhi);
  return true;
}

Smoother::Node& Smoother::new_unit(const std::string& key, const Eigen::Vector3d& pose, double t,
                                   bool heading) {
  Node& n = nodes_[key];
  n.kind = key.rfind("l:", 0) == 0 ? Kind::kLandmark : Kind::kUnit;
  n.has_heading = heading;
  // A unit's states lie on the grid: placed at the grid time before t (it moves a few cm).
  State s{next_id_++, n.kind == Kind::kUnit ? grid_floor(t) : t, Eigen::Vector4d::Zero(), -1, true};
  s.x.head<3>() = pose;
  if (n.kind == Kind::kLandmark) s.x.z() = 0.0;
  n.states = {s};
  return n;
}

double Smoother::grid_floor(double t) const {
  const double step = options_.state_interval_s;
  return step * std::floor(t / step + 1e-9);
}

// The unit's state at grid time t, made (from the pose its chain implies there) if missing.
std::uint64_t Smoother::state_on_grid(Node& n, const std::string& key, double t) {
  constexpr double kSame = 1e-9;
  auto later = std::lower_bound(n.states.begin(), n.states.end(), t - kSame,
                                [](const State& s, double v) { return s.t < v; });
  if (later != n.states.end() && later->t - t <= kSame) return later->id;
  const State* near = later == n.states.end() ? &n.states.back() : &*later;
  Eigen::Vector3d pose = near->x.head<3>();
  if (!pose_at(key, t, pose)) pose = near->x.head<3>();
  State s{next_id_++, t, Eigen::Vector4d::Zero(), -1, false};
  s.x << pose, near->x(kV);
  if (later == n.states.begin()) {
    // A new first state: the chain's weak priors move to it.
    s.head_prior = later->head_prior;
    later->head_prior = false;
  }
  return n.states.insert(later, s)->id;
}

// Where node `key` is at time t: an anchor's or landmark's one state; a unit between the
// grid states before and after t.
Smoother::End Smoother::end_at(const std::string& key, double t) {
  Node& n = nodes_.at(key);
  if (n.kind != Kind::kUnit) return {n.states.front().id, 0, 0.0};
  const double t0 = grid_floor(t);
  const double alpha = std::clamp((t - t0) / options_.state_interval_s, 0.0, 1.0);
  End e{state_on_grid(n, key, t0), 0, 0.0};
  if (alpha > 1e-6) {
    e.s1 = state_on_grid(n, key, t0 + options_.state_interval_s);
    e.alpha = alpha;
  }
  return e;
}

// Places `unit` from two of its readings near time t of two placed nodes (two_point.hpp);
// the readings must agree with the targets' distance (3σ plus slack), else one is an outlier
// or the unit turned between them.
bool Smoother::two_point(const std::string& unit, double t) {
  const Reading* a = nullptr;
  for (auto it = readings_.rbegin(); it != readings_.rend(); ++it) {
    const Reading& r = *it;
    if (r.from != unit || std::abs(r.m.t - t) > kTwoPointMaxAgeS) continue;
    Eigen::Vector3d pb, pa;
    if (!pose_at(r.to, r.m.t, pb)) continue;
    if (a == nullptr) {
      a = &r;
      continue;
    }
    if (r.to == a->to || !pose_at(a->to, a->m.t, pa)) continue;
    const Eigen::Vector2d qa = a->m.rho * heading_vector(a->m.theta);
    const Eigen::Vector2d qb = r.m.rho * heading_vector(r.m.theta);
    const double baseline = (qa - qb).norm();
    if (baseline < kTwoPointMinBaselineMm) continue;
    const double len_sigma = 3.0 * (a->m.sigma_rho + r.m.sigma_rho + a->m.rho * a->m.sigma_theta +
                                    r.m.rho * r.m.sigma_theta) +
                             2.0 * options_.gate_slack_mm;
    if (std::abs((pa.head<2>() - pb.head<2>()).norm() - baseline) > len_sigma) continue;
    Eigen::Matrix<double, 8, 1> z;
    z << a->m.rho, a->m.theta, r.m.rho, r.m.theta, pa.x(), pa.y(), pb.x(), pb.y();
    new_unit(unit, plugin_common::two_point_pose(z), a->m.t, true);
    ++stats_.bootstrapped;
    return true;
  }
  return false;
}

// Options::reinit_after: the last solve's gate verdicts on the readings of the last
// reinit_span_s seconds, per node. The node with the largest rejected share goes first, and
// the readings it shared no longer count against the others: a unit read only by a lost one
// is not lost itself.
void Smoother::replace_lost_units() {
  if (options_.reinit_after <= 0) return;
  double newest = -std::numeric_limits<double>::infinity();
  for (const Reading& r : readings_) newest = std::max(newest, r.m.t);
  std::unordered_set<std::string> removed;
  for (;;) {
    struct Count {
      int used = 0, rejected = 0;
    };
    std::map<std::string, Count> counts;
    for (const Reading& r : readings_) {
      if (!r.placed() || r.m.t < newest - options_.reinit_span_s) continue;
      if (removed.count(r.from) || removed.count(r.to)) continue;
      for (const std::string* k : {&r.from, &r.to}) {
        Count& c = counts[*k];
        ++c.used;
        if (r.rejected) ++c.rejected;
      }
    }
    const std::string* worst = nullptr;
    double worst_share = 0.5;
    for (const auto& [key, c] : counts) {
      const auto it = nodes_.find(key);
      if (it == nodes_.end() || it->second.kind == Kind::kAnchor) continue;
      const double share = static_cast<double>(c.rejected) / c.used;
      if (c.rejected >= options_.reinit_after && share > worst_share) {
        worst = &key;
        worst_share = share;
      }
    }
    if (worst == nullptr) return;
    const std::string key = *worst;
    remove_node(key);
    removed.insert(key);
    ++stats_.replaced;
  }
}

// Removes a node's states: they leave the marginalization prior by the Schur complement (what
// the prior knew of the others through them stays, as if they had been marginalized), and its
// readings wait to be attached again once place_nodes has placed it anew.
void Smoother::remove_node(const std::string& key) {
  Node& node = nodes_.at(key);
  std::unordered_set<std::uint64_t> ids;
  for (const State& s : node.states) ids.insert(s.id);
  std::vector<int> keep, drop;
  for (std::size_t i = 0; i < prior_.vars.size(); ++i)
    (ids.count(prior_.vars[i].state) ? drop : keep).push_back(static_cast<int>(i));
  if (!drop.empty()) {
    const auto nk = static_cast<Eigen::Index>(keep.size());
    const Eigen::MatrixXd hkk = prior_.h(keep, keep), hkd = prior_.h(keep, drop);
    Eigen::MatrixXd hdd = prior_.h(drop, drop);
    // The dropped block may be only semi-definite (a heading nothing fixed): a tiny ridge.
    hdd.diagonal().array() += 1e-9 * (1.0 + hdd.diagonal().cwiseAbs().maxCoeff());
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(hdd);
    Prior p;
    p.h = hkk - hkd * ldlt.solve(hkd.transpose());
    p.h = 0.5 * (p.h + p.h.transpose()).eval();
    p.g = prior_.g(keep) - hkd * ldlt.solve(Eigen::VectorXd(prior_.g(drop)));
    p.x0 = prior_.x0(keep);
    p.vars.reserve(static_cast<std::size_t>(nk));
    for (int i : keep) p.vars.push_back(prior_.vars[static_cast<std::size_t>(i)]);
    prior_ = std::move(p);
  }
  nodes_.erase(key);
  for (Reading& r : readings_) {
    if (r.from != key && r.to != key) continue;
    r.from_at = r.to_at = End{};
    r.rejected = false;
  }
}

// Gives nodes nobody has placed yet a first value, by the chain of thesis Fig. 3.1: a node
// read by a node with a full pose gets a position (eq. 4.35); a positioned unit reading a
// positioned node gets its heading (eq. 4.49); an unplaced unit reading two placed nodes gets
// its pose (two_point). Newest readings first: a node placed again (replace_lost_units) must
// not be placed by the old reading that lost it. Repeated while anything changes.
void Smoother::place_nodes() {
  for (int round = 0; round < 8; ++round) {
    bool changed = false;
    for (auto rit = readings_.rbegin(); rit != readings_.rend(); ++rit) {
      const Reading& r = *rit;
      if (r.placed()) continue;
      const auto f = nodes_.find(r.from);
      const bool from_placed = f != nodes_.end();
      const bool to_placed = nodes_.count(r.to) > 0;
      Eigen::Vector3d pf, pt;
      if (from_placed && f->second.has_heading && !to_placed && pose_at(r.from, r.m.t, pf)) {
        pt.head<2>() = pf.head<2>() + r.m.rho * heading_vector(pf.z() + r.m.theta);
        pt.z() = 0.0;
        new_unit(r.to, pt, r.m.t, false);
        changed = true;
      } else if (from_placed && !f->second.has_heading && to_placed && pose_at(r.from, r.m.t, pf) &&
                 pose_at(r.to, r.m.t, pt)) {
        const Eigen::Vector2d d = pt.head<2>() - pf.head<2>();
        const double phi = wrap_angle(std::atan2(d.y(), d.x()) - r.m.theta);
        for (State& s : f->second.states) s.x(kPhi) = phi;
        f->second.has_heading = true;
        changed = true;
      } else if (!from_placed && to_placed) {
        changed = two_point(r.from, r.m.t) || changed;
      }
    }
    if (!changed) break;
  }
}

void Smoother::attach_states() {
  for (Reading& r : readings_) {
    if (r.placed() || !nodes_.count(r.from) || !nodes_.count(r.to)) continue;
    r.from_at = end_at(r.from, r.m.t);
    r.to_at = end_at(r.to, r.m.t);
  }
}

// A heading wrong by more than Options::reseed_heading_rad (an unseen turn, a start π off) is
// outside what Gauss-Newton can linearize back: when two of a unit's readings near each other
// in time, each consistent in range with its target, agree on another heading, the unit's
// states from the older of the two on are given the heading their nearest such reading implies.
void Smoother::reseed_headings() {
  struct Implied {
    double t, phi;
  };
  std::map<std::string, std::vector<Implied>> by_unit;
  for (const Reading& r : readings_) {
    if (!r.placed()) continue;
    const Node& from = nodes_.at(r.from);
    Eigen::Vector3d pf, pt;
    if (from.kind != Kind::kUnit || !from.has_heading || !pose_at(r.from, r.m.t, pf) ||
        !pose_at(r.to, r.m.t, pt))
      continue;
    const Eigen::Vector2d d = pt.head<2>() - pf.head<2>();
    const double range_slack = 3.0 * r.m.sigma_rho + 3.0 * options_.gate_slack_mm;
    if (std::abs(d.norm() - r.m.rho) > range_slack) continue;
    const double phi = wrap_angle(std::atan2(d.y(), d.x()) - r.m.theta);
    if (std::abs(wrap_angle(phi - pf.z())) > options_.reseed_heading_rad)
      by_unit[r.from].push_back({r.m.t, phi});
  }
  for (auto& [key, implied] : by_unit) {
    if (implied.size() < 2) continue;
    const Implied& newest = implied.back();
    const Implied* other = nullptr;
    for (auto it = std::next(implied.rbegin()); it != implied.rend(); ++it) {
      if (newest.t - it->t > kTwoPointMaxAgeS) break;
      if (std::abs(wrap_angle(it->phi - newest.phi)) < options_.reseed_heading_rad) other = &*it;
    }
    if (other == nullptr) continue;
    Node& n = nodes_.at(key);
    for (State& s : n.states) {
      if (s.t < grid_floor(other->t)) continue;
      const Implied* best = &newest;
      for (const Implied& i : implied)
        if (i.t >= other->t && std::abs(i.t - s.t) < std::abs(best->t - s.t)) best = &i;
      s.x(kPhi) = best->phi;
      s.x(kV) = std::abs(s.x(kV));
    }
    ++stats_.headings_reseeded;
  }
}

namespace {

swl_unit_estimate known_estimate(const swl_unit& u) {
  swl_unit_estimate e{};
  e.resolution = SWL_FULL_POSE;
  std::copy(u.pose, u.pose + 3, e.pose);
  std::copy(u.cov, u.cov + 9, e.cov);
  return e;
}

}  // namespace

bool Smoother::solve(const swl_problem& problem, swl_solution& out, std::string& error) {
  if (!plugin_common::validate_problem(problem, error)) return false;
  if (!sync_known_units(problem)) {
    error = "a known unit's cov is not positive semi-definite";
    return false;
  }
  ++stats_.solves;
  take_in(problem);
  replace_lost_units();
  place_nodes();
  attach_states();
  reseed_headings();
  for (Reading& r : readings_) r.rejected = false;

  Solver solver(*this);
  stats_.variables = static_cast<std::uint32_t>(solver.number(nullptr));
  stats_.prior_variables = static_cast<std::uint32_t>(prior_.vars.size());
  if (!solver.minimise(error)) return false;
  const bool have_cov = solver.covariances();
  stats_.rejected_now = 0;
  for (Reading& r : readings_) {
    if (!r.rejected) continue;
    ++stats_.rejected_now;
    if (!r.ever_rejected) ++stats_.rejected;
    r.ever_rejected = true;
  }

  // Output at problem.t: each node's newest state, a unit's moved on along its heading.
  const double q_along = options_.along_noise, q_lat = options_.lateral_noise;
  for (std::uint32_t i = 0; i < problem.unit_count; ++i) {
    const swl_unit& u = problem.units[i];
    out.units[i] = swl_unit_estimate{};
    if (u.known != 0) {
      out.units[i] = known_estimate(u);
      continue;
    }
    const auto it = nodes_.find(plugin_common::node_key(problem, i));
    if (it == nodes_.end() || it->second.states.empty() || !have_cov) continue;
    const Node& n = it->second;
    const State& s = n.states.back();
    // The newest grid state may lie up to one interval past problem.t: tau is then negative,
    // and the motion model's noise is added for |tau| all the same.
    const double tau = problem.t - s.t;
    const double span = std::abs(tau);
    const double phi = s.x(kPhi), v = s.x(kV), c = std::cos(phi), sn = std::sin(phi);
    Eigen::Matrix4d sigma;
    for (int r = 0; r < 4; ++r)
      for (int k = 0; k < 4; ++k) sigma(r, k) = solver.cov(s.var + r, s.var + k);
    Eigen::Matrix<double, 3, 4> j;
    j << 1, 0, -v * tau * sn, tau * c, 0, 1, v * tau * c, tau * sn, 0, 0, 1, 0;
    Eigen::Matrix3d p = j * sigma * j.transpose();
    const Eigen::Rotation2Dd rot(phi);
    const Eigen::Vector2d qd(q_along * span + options_.speed_noise * span * span * span / 3.0,
                             q_lat * span);
    p.topLeftCorner<2, 2>() +=
        rot.toRotationMatrix() * qd.asDiagonal() * rot.toRotationMatrix().transpose();
    p(2, 2) += options_.heading_noise * span;
    if (options_.drop_sigma_mm > 0.0 && !(std::sqrt(p(0, 0) + p(1, 1)) <= options_.drop_sigma_mm))
      continue;
    swl_unit_estimate& e = out.units[i];
    e.resolution = n.has_heading ? SWL_FULL_POSE : SWL_POSITION_ONLY;
    e.pose[0] = s.x(kX) + v * tau * c;
    e.pose[1] = s.x(kY) + v * tau * sn;
    const int dims = n.has_heading ? 3 : 2;
    e.pose[2] = n.has_heading ? phi : 0.0;
    for (int r = 0; r < dims; ++r)
      for (int k = 0; k < dims; ++k) e.cov[r * 3 + k] = p(r, k);
  }
  for (std::uint32_t i = 0; i < problem.landmark_count; ++i) {
    out.landmarks[i] = swl_landmark_estimate{};
    const auto it = nodes_.find(plugin_common::node_key(problem, problem.unit_count + i));
    if (it == nodes_.end() || !have_cov) continue;
    const State& s = it->second.states.front();
    swl_landmark_estimate& e = out.landmarks[i];
    e.resolution = SWL_POSITION_ONLY;
    e.position[0] = s.x(kX);
    e.position[1] = s.x(kY);
    for (int r = 0; r < 2; ++r)
      for (int k = 0; k < 2; ++k) e.cov[r * 2 + k] = solver.cov(s.var + r, s.var + k);
  }

  // Marginalize the states older than the window (each unit keeps its newest).
  double newest = horizon_;
  for (const Reading& r : readings_) newest = std::max(newest, r.m.t);
  const double horizon = newest - options_.window_s;
  std::unordered_set<std::uint64_t> leaving;
  for (auto& [key, node] : nodes_) {
    if (node.kind != Kind::kUnit) continue;
    for (std::size_t k = 0; k + 1 < node.states.size(); ++k)
      if (node.states[k].t < horizon) leaving.insert(node.states[k].id);
  }
  if (!leaving.empty()) {
    solver.marginalize(leaving);
    for (auto& [key, node] : nodes_) {
      for (const State& s : node.states)
        if (leaving.count(s.id)) node.gone = s;  // by time: the newest leaving ends up here
      std::erase_if(node.states, [&](const State& s) { return leaving.count(s.id) > 0; });
    }
    stats_.marginalized_states += leaving.size();
  }
  if (horizon > horizon_) {
    std::erase_if(readings_, [&](const Reading& r) {
      const bool gone = r.touches(leaving) || (!r.placed() && grid_floor(r.m.t) < horizon);
      if (gone && r.rejected) ++stats_.outliers_marginalized;
      return gone;
    });
    horizon_ = horizon;
    std::erase_if(seen_, [&](const auto& kv) { return kv.second < horizon_; });
  }
  return true;
}

bool Smoother::smoothed(const swl_problem& problem, double t, swl_solution& out,
                        std::string& error) const {
  if (!plugin_common::validate_problem(problem, error)) return false;
  for (std::uint32_t i = 0; i < problem.unit_count; ++i) {
    const swl_unit& u = problem.units[i];
    out.units[i] = u.known != 0 ? known_estimate(u) : swl_unit_estimate{};
    if (u.known != 0) continue;
    const std::string key = plugin_common::node_key(problem, i);
    const auto it = nodes_.find(key);
    Eigen::Vector3d pose;
    if (t < horizon_ || it == nodes_.end() || it->second.states.empty()) continue;
    const Node& n = it->second;
    // After its newest state by more than an interval, the answer would be a guess along its
    // last heading (the causal output, with its growing covariance, covers that).
    if (t > n.states.back().t + options_.state_interval_s) continue;
    if (t < n.states.front().t - 1e-9) {
      // Between the newest marginalized state and the oldest kept one.
      if (!n.gone || t < n.gone->t - 1e-9) continue;
      const State& a = *n.gone;
      const State& b = n.states.front();
      pose = interpolate(a, b, (t - a.t) / std::max(b.t - a.t, 1e-9));
    } else if (!pose_at(key, t, pose)) {
      continue;
    }
    swl_unit_estimate& e = out.units[i];
    e.resolution = n.has_heading ? SWL_FULL_POSE : SWL_POSITION_ONLY;
    e.pose[0] = pose.x();
    e.pose[1] = pose.y();
    e.pose[2] = n.has_heading ? pose.z() : 0.0;
  }
  for (std::uint32_t i = 0; i < problem.landmark_count; ++i) {
    out.landmarks[i] = swl_landmark_estimate{};
    const auto it = nodes_.find(plugin_common::node_key(problem, problem.unit_count + i));
    if (it == nodes_.end() || it->second.states.empty()) continue;
    swl_landmark_estimate& e = out.landmarks[i];
    e.resolution = SWL_POSITION_ONLY;
    e.position[0] = it->second.states.front().x(kX);
    e.position[1] = it->second.states.front().x(kY);
  }
  return true;
}

}  // namespace swarmloc::smoother
