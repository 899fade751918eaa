#include "swarmloc/base/assignment.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <tuple>

#include "swarmloc/transport/messages.hpp"

namespace swarmloc::base {

hal::Status AssignmentConfig::validate(std::string_view source) const {
  auto bad = [&](const char* key, const std::string& why) {
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           fmt::format("{}: assignment.{}: {}", source, key, why));
  };
  if (targets_per_unit < 1 || targets_per_unit > 8)
    return bad("targets_per_unit", "must be in 1..8");
  if (!(period_s > 0)) return bad("period_s", "must be > 0");
  if (!(min_range_mm >= 0)) return bad("min_range_mm", "must be >= 0");
  if (!(max_range_mm > min_range_mm)) return bad("max_range_mm", "must exceed min_range_mm");
  if (!(clearance_mm >= 0)) return bad("clearance_mm", "must be >= 0");
  if (!(hysteresis > 0 && hysteresis <= 1)) return bad("hysteresis", "must be in (0, 1]");
  if (!(max_speed_mm_s >= 0)) return bad("max_speed_mm_s", "must be >= 0");
  if (!(lost_sigma_mm > 0)) return bad("lost_sigma_mm", "must be > 0");
  if (!(sigma_rho_mm > 0) || !(sigma_theta_rad > 0))
    return bad("sigma_rho_mm", "sigmas must be > 0");
  return {};
}

bool sight_blocked(double ax, double ay, double bx, double by, double px, double py,
                   double clearance) {
  const double dx = bx - ax, dy = by - ay;
  const double len2 = dx * dx + dy * dy;
  if (len2 <= 0) return false;
  const double s = ((px - ax) * dx + (py - ay) * dy) / len2;
  if (s <= 0 || s >= 1) return false;  // beside or behind an end: not in the way
  return std::hypot(ax + s * dx - px, ay + s * dy - py) < clearance;
}

namespace {

bool contains(const std::vector<std::string>& list, const std::string& id) {
  return std::find(list.begin(), list.end(), id) != list.end();
}

using Plans = std::vector<std::vector<std::string>>;  // by unit, in `units` order

// One assignment: the nodes as the base sees them (lost ones unplaced) and the three passes
// over them (the header's ranking, coverage and bootstrap).
class Assigner {
 public:
  Assigner(const std::vector<AssignedUnit>& units, const std::vector<NodeState>& given,
           const AssignmentConfig& c)
      : units_(units), nodes_(given), c_(c), k_(static_cast<std::size_t>(c.targets_per_unit)) {
    for (auto& n : nodes_)
      if (!n.known && n.has_position && n.sigma_mm > c_.lost_sigma_mm)
        n.has_position = n.has_heading = false;  // lost
  }

  Plans run() {
    Plans out(units_.size());
    for (std::size_t i = 0; i < units_.size(); ++i) out[i] = ranked_plan(i);
    coverage_pass(out);
    bootstrap_pass(out);
    return out;
  }

 private:
  const NodeState* node(const std::string& id) const {
    for (const auto& n : nodes_)
      if (n.id == id) return &n;
    return nullptr;
  }

  std::vector<std::string> candidates_of(const AssignedUnit& u) const {
    std::vector<std::string> ids = u.candidates;
    if (ids.empty())
      for (const auto& n : nodes_)
        if (n.id != u.id) ids.push_back(n.id);
    return ids;
  }

  bool visible(const NodeState& a, const NodeState& b) const {
    const double d = std::hypot(b.x_mm - a.x_mm, b.y_mm - a.y_mm);
    if (d < c_.min_range_mm || d > c_.max_range_mm) return false;
    for (const auto& o : nodes_)
      if (o.has_position && o.id != a.id && o.id != b.id &&
          sight_blocked(a.x_mm, a.y_mm, b.x_mm, b.y_mm, o.x_mm, o.y_mm, c_.clearance_mm))
        return false;
    return true;
  }

  // The measurement's own position error at range d.
  double measurement_var(double d) const {
    // the LIDAR-Lite's σ ≈ 2.5 cm below 5 m grows to ~10 cm beyond (at 8 m here).
    const double s_rho =
        c_.sigma_rho_mm * (1.0 + 3.0 * std::clamp((d - 5000.0) / 3000.0, 0.0, 1.0));
    return s_rho * s_rho + std::pow(c_.sigma_theta_rad * d, 2);
  }

  double cost(const NodeState& a, const NodeState& b) const {
    const double d = std::hypot(b.x_mm - a.x_mm, b.y_mm - a.y_mm);
    return std::sqrt(measurement_var(d) + b.sigma_mm * b.sigma_mm);
  }

  // What one reading a → b is worth: the information it brings each end that is estimated,
  // as for a scalar Gaussian, log(1 + σ²/r): σ² the end's position variance, r the reading's
  // error at that range plus the other end's variance. A reading places b only when a has a
  // heading; a reading by a unit without one is what fixes that heading (eq. 4.49), with the
  // prior a uniform angle (variance π²/3) and the bearing error σ_θ² + (σ_a² + σ_b²)/d² (a far
  // target fixes a heading better, a near one pins a position better). No estimate is better
  // than one reading (σ ≥ σ_ρ); an anchor's is its given covariance.
  double reading_value(const NodeState& a, const NodeState& b) const {
    const double d = std::hypot(b.x_mm - a.x_mm, b.y_mm - a.y_mm);
    const double m = measurement_var(d);
    auto var = [&](const NodeState& n) {
      return std::pow(n.known ? n.sigma_mm : std::max(n.sigma_mm, c_.sigma_rho_mm), 2);
    };
    const double va = var(a), vb = var(b);
    double g = 0;
    if (!a.known) {
      g += std::log1p(va / (m + vb));
      if (!a.has_heading) {
        const double bearing_var =
            c_.sigma_theta_rad * c_.sigma_theta_rad + (va + vb) / std::max(d * d, 1.0);
        g += std::log1p(std::numbers::pi * std::numbers::pi / 3.0 / bearing_var);
      }
    }
    if (!b.known && a.has_heading) g += std::log1p(vb / (m + va));
    return g;
  }

  // A reading from a unit with a full pose is what starts, fixes or restores the other end.
  bool covered(const Plans& out, const std::string& id) const {
    for (std::size_t i = 0; i < units_.size(); ++i) {
      const NodeState* me = node(units_[i].id);
      if (me && me->has_heading && contains(out[i], id)) return true;
    }
    return false;
  }

  // Unit i's targets in view by what a reading is worth, its current ones favoured; empty for a
  // unit the base cannot place (the bootstrap pass gives it its plan).
  std::vector<std::string> ranked_plan(std::size_t i) const {
    const AssignedUnit& u = units_[i];
    const NodeState* me = node(u.id);
    if (!me || !me->has_position) return {};
    std::vector<std::pair<double, std::string>> ranked;
    for (const auto& id : candidates_of(u)) {
      const NodeState* t = node(id);
      if (!t || !t->has_position || id == u.id || !visible(*me, *t)) continue;
      double worth = reading_value(*me, *t);
      if (!(worth > 0)) continue;  // an anchor ranging an anchor learns nothing
      if (contains(u.current, id)) worth /= c_.hysteresis;
      ranked.emplace_back(-worth, id);
    }
    std::sort(ranked.begin(), ranked.end());
    // A search for a unit the base cannot place yet goes on until it is found (or times out
    // in the runtime and the coverage pass below hands it on).
    std::string searching;
    for (const auto& id : u.current)
      if (const NodeState* t = node(id); t && !t->known && !t->has_position && searching.empty())
        searching = id;
    const std::size_t placed_slots = searching.empty() || !me->has_heading ? k_ : k_ - 1;
    std::vector<std::string> plan;
    for (std::size_t r = 0; r < ranked.size() && r < placed_slots; ++r)
      plan.push_back(ranked[r].second);
    if (!searching.empty() && me->has_heading) plan.push_back(searching);
    // Nothing worth ranging in view: better its old plan than an idle LiDAR.
    if (plan.empty()) plan = u.current;
    if (plan.size() > k_) plan.resize(k_);
    return plan;
  }

  // Adds `id` to a plan; a full plan's worst (last) choice makes way.
  void give(std::vector<std::string>& plan, const std::string& id) const {
    if (plan.size() >= k_)
      plan.back() = id;
    else
      plan.push_back(id);
  }

  // Coverage: an estimated (not anchor) unit no full-pose unit measures loses its track first;
  // give it to the placed unit with a full pose that sees it best.
  void coverage_pass(Plans& out) const {
    for (const auto& n : nodes_) {
      if (n.known || !n.has_position || covered(out, n.id)) continue;
      double best = std::numeric_limits<double>::infinity();
      std::size_t who = units_.size();
      for (std::size_t i = 0; i < units_.size(); ++i) {
        const NodeState* me = node(units_[i].id);
        if (!me || !me->has_heading || me->id == n.id) continue;
        if (!contains(candidates_of(units_[i]), n.id) || !visible(*me, n)) continue;
        // The measuring end's own uncertainty carries into the target's estimate.
        const double score = std::hypot(cost(*me, n), me->sigma_mm);
        if (score < best) best = score, who = i;
      }
      if (who != units_.size()) give(out[who], n.id);
    }
  }

  bool has_unplaced_target(const std::vector<std::string>& plan) const {
    return std::any_of(plan.begin(), plan.end(), [&](const std::string& id) {
      const NodeState* t = node(id);
      return t && !t->known && !t->has_position;
    });
  }

  // A placed unit with a full pose, not searching for another unplaced one, that can detect n.
  bool free_searcher(const Plans& out, std::size_t i, const NodeState& n) const {
    const NodeState* me = node(units_[i].id);
    return me && me->has_heading && me->id != n.id && !has_unplaced_target(out[i]) &&
           contains(candidates_of(units_[i]), n.id);
  }

  // The unit searching for unplaced n (see bootstrap_pass), handing n to one if nobody is yet;
  // units_.size() if none can.
  std::size_t searcher_for(Plans& out, const NodeState& n) const {
    const std::size_t none = units_.size();
    for (std::size_t i = 0; i < units_.size(); ++i) {
      const NodeState* me = node(units_[i].id);
      if (me && me->has_heading && contains(out[i], n.id)) return i;  // already searching for it
    }
    std::size_t who = none, pick = none;
    for (const auto& seen : n.ranged)
      for (std::size_t i = 0; i < units_.size() && who == none; ++i)
        if (units_[i].id == seen && free_searcher(out, i, n)) who = i;
    std::tuple<double, std::size_t> best{std::numeric_limits<double>::infinity(), 0};
    for (std::size_t i = 0; i < units_.size() && who == none; ++i) {
      if (!free_searcher(out, i, n)) continue;
      const NodeState* me = node(units_[i].id);
      const auto cands = candidates_of(units_[i]);
      const auto at =
          static_cast<std::size_t>(std::find(cands.begin(), cands.end(), n.id) - cands.begin());
      const std::tuple<double, std::size_t> score{me->known ? -1.0 : me->sigma_mm, at};
      if (score < best) best = score, pick = i;
    }
    if (who == none) who = pick;
    if (who != none) give(out[who], n.id);
    return who;
  }

  // The plan of unplaced unit i: its searcher first, then the placed nodes of its current
  // plan, then its other placed candidates in the order it lists them. A reading of a placed
  // node fixes its heading as soon as it has a position; until anything is placed it keeps
  // its plan.
  std::vector<std::string> unplaced_plan(std::size_t i, const std::string& searcher) const {
    std::vector<std::string> list;
    const auto cands = candidates_of(units_[i]);
    auto add = [&](const std::string& id) {
      const NodeState* t = node(id);
      if (list.size() < k_ && t && t->has_position && id != units_[i].id && !contains(list, id) &&
          contains(cands, id))
        list.push_back(id);
    };
    if (!searcher.empty()) add(searcher);
    for (const auto& id : units_[i].current) add(id);
    for (const auto& id : cands) add(id);
    std::vector<std::string> plan = list.empty() ? units_[i].current : list;
    if (plan.size() > k_) plan.resize(k_);
    return plan;
  }

  // Bootstrap: a unit the base cannot place gets a position only when a unit with a full pose
  // measures it, and a heading when it then measures a placed node (eq. 4.47–4.49, the
  // inter-calibration of §3.3). Where it is nobody knows, but a search sweep finds it within
  // range: each such unit no full-pose unit looks for is handed to a placed unit not already
  // searching: first one it ranged lately (it is in that one's range and sight: the base saw
  // the reading), newest first; else anchors first (exact poses), then the best-known, among
  // equals the one that lists it earliest (its plan lists candidates nearest first at
  // deployment). The unplaced unit in turn ranges its searcher, so the two readings that
  // place it come together.
  void bootstrap_pass(Plans& out) const {
    std::vector<std::string> searcher_of(units_.size());
    for (const auto& n : nodes_) {
      if (n.known || n.has_position) continue;
      const std::size_t who = searcher_for(out, n);
      if (who == units_.size()) continue;
      for (std::size_t j = 0; j < units_.size(); ++j)
        if (units_[j].id == n.id) searcher_of[j] = units_[who].id;
    }
    for (std::size_t i = 0; i < units_.size(); ++i) {
      const NodeState* me = node(units_[i].id);
      if (!me || !me->has_position) out[i] = unplaced_plan(i, searcher_of[i]);
    }
  }

  const std::vector<AssignedUnit>& units_;
  std::vector<NodeState> nodes_;
  const AssignmentConfig& c_;
  std::size_t k_;
};

}  // namespace

std::vector<std::vector<std::string>> assign_targets(const std::vector<AssignedUnit>& units,
                                                     const std::vector<NodeState>& given,
                                                     const AssignmentConfig& c) {
  return Assigner(units, given, c).run();
}

}  // namespace swarmloc::base
