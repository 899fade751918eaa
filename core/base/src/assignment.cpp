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
    return hal::make_error(hal::ErrorKind::invalid_argument, fmt::format("{}: assignment.{}: {}", source, key, why));
  };
  if (targets_per_unit < 1 || targets_per_unit > 8) return bad("targets_per_unit", "must be in 1..8");
  if (!(period_s > 0)) return bad("period_s", "must be > 0");
  if (!(min_range_mm >= 0)) return bad("min_range_mm", "must be >= 0");
  if (!(max_range_mm > min_range_mm)) return bad("max_range_mm", "must exceed min_range_mm");
  if (!(clearance_mm >= 0)) return bad("clearance_mm", "must be >= 0");
  if (!(hysteresis > 0 && hysteresis <= 1)) return bad("hysteresis", "must be in (0, 1]");
  if (!(max_speed_mm_s >= 0)) return bad("max_speed_mm_s", "must be >= 0");
  if (!(lost_sigma_mm > 0)) return bad("lost_sigma_mm", "must be > 0");
  if (!(sigma_rho_mm > 0) || !(sigma_theta_rad > 0)) return bad("sigma_rho_mm", "sigmas must be > 0");
  return {};
}

bool sight_blocked(double ax, double ay, double bx, double by, double px, double py, double clearance) {
  const double dx = bx - ax, dy = by - ay;
  const double len2 = dx * dx + dy * dy;
  if (len2 <= 0) return false;
  const double s = ((px - ax) * dx + (py - ay) * dy) / len2;
  if (s <= 0 || s >= 1) return false;  // beside or behind an end: not in the way
  return std::hypot(ax + s * dx - px, ay + s * dy - py) < clearance;
}

std::vector<std::vector<std::string>> assign_targets(const std::vector<AssignedUnit>& units,
                                                     const std::vector<NodeState>& given,
                                                     const AssignmentConfig& c) {
  const auto k = static_cast<std::size_t>(c.targets_per_unit);
  std::vector<NodeState> nodes = given;
  for (auto& n : nodes)
    if (!n.known && n.has_position && n.sigma_mm > c.lost_sigma_mm) n.has_position = n.has_heading = false;  // lost
  auto node = [&](const std::string& id) -> const NodeState* {
    for (const auto& n : nodes)
      if (n.id == id) return &n;
    return nullptr;
  };
  auto candidates_of = [&](const AssignedUnit& u) {
    std::vector<std::string> ids = u.candidates;
    if (ids.empty())
      for (const auto& n : nodes)
        if (n.id != u.id) ids.push_back(n.id);
    return ids;
  };
  auto contains = [](const std::vector<std::string>& list, const std::string& id) {
    return std::find(list.begin(), list.end(), id) != list.end();
  };
  auto visible = [&](const NodeState& a, const NodeState& b) {
    const double d = std::hypot(b.x_mm - a.x_mm, b.y_mm - a.y_mm);
    if (d < c.min_range_mm || d > c.max_range_mm) return false;
    for (const auto& o : nodes)
      if (o.has_position && o.id != a.id && o.id != b.id &&
          sight_blocked(a.x_mm, a.y_mm, b.x_mm, b.y_mm, o.x_mm, o.y_mm, c.clearance_mm))
        return false;
    return true;
  };
  // The measurement's own position error at range d.
  auto measurement_var = [&](double d) {
    // the LIDAR-Lite's σ ≈ 2.5 cm below 5 m grows to ~10 cm beyond (at 8 m here).
    const double s_rho = c.sigma_rho_mm * (1.0 + 3.0 * std::clamp((d - 5000.0) / 3000.0, 0.0, 1.0));
    return s_rho * s_rho + std::pow(c.sigma_theta_rad * d, 2);
  };
  auto cost = [&](const NodeState& a, const NodeState& b) {
    const double d = std::hypot(b.x_mm - a.x_mm, b.y_mm - a.y_mm);
    return std::sqrt(measurement_var(d) + b.sigma_mm * b.sigma_mm);
  };
  // What one reading a → b is worth: the information it brings each end that is estimated,
  // as for a scalar Gaussian, log(1 + σ²/r): σ² the end's position variance, r the reading's
  // error at that range plus the other end's variance. A reading places b only when a has a
  // heading; a reading by a unit without one is what fixes that heading (eq. 4.49), with the
  // prior a uniform angle (variance π²/3) and the bearing error σ_θ² + (σ_a² + σ_b²)/d² (a far
  // target fixes a heading better, a near one pins a position better). No estimate is better
  // than one reading (σ ≥ σ_ρ); an anchor's is its given covariance.
  auto benefit = [&](const NodeState& a, const NodeState& b) {
    const double d = std::hypot(b.x_mm - a.x_mm, b.y_mm - a.y_mm);
    const double m = measurement_var(d);
    auto var = [&](const NodeState& n) { return std::pow(n.known ? n.sigma_mm : std::max(n.sigma_mm, c.sigma_rho_mm), 2); };
    const double va = var(a), vb = var(b);
    double g = 0;
    if (!a.known) {
      g += std::log1p(va / (m + vb));
      if (!a.has_heading) {
        const double bearing_var = c.sigma_theta_rad * c.sigma_theta_rad + (va + vb) / std::max(d * d, 1.0);
        g += std::log1p(std::numbers::pi * std::numbers::pi / 3.0 / bearing_var);
      }
    }
    if (!b.known && a.has_heading) g += std::log1p(vb / (m + va));
    return g;
  };
  // A reading from a unit with a full pose is what starts, fixes or restores the other end.
  auto covered = [&](const std::vector<std::vector<std::string>>& out, const std::string& id) {
    for (std::size_t i = 0; i < units.size(); ++i) {
      const NodeState* me = node(units[i].id);
      if (me && me->has_heading && contains(out[i], id)) return true;
    }
    return false;
  };

  std::vector<std::vector<std::string>> out(units.size());
  for (std::size_t i = 0; i < units.size(); ++i) {
    const AssignedUnit& u = units[i];
    const NodeState* me = node(u.id);
    if (!me || !me->has_position) continue;  // the bootstrap pass below gives it its plan
    std::vector<std::pair<double, std::string>> ranked;
    for (const auto& id : candidates_of(u)) {
      const NodeState* t = node(id);
      if (!t || !t->has_position || id == u.id || !visible(*me, *t)) continue;
      double worth = benefit(*me, *t);
      if (!(worth > 0)) continue;  // an anchor ranging an anchor learns nothing
      if (contains(u.current, id)) worth /= c.hysteresis;
      ranked.emplace_back(-worth, id);
    }
    std::sort(ranked.begin(), ranked.end());
    // A search for a unit the base cannot place yet goes on until it is found (or times out
    // in the runtime and the coverage pass below hands it on).
    std::string searching;
    for (const auto& id : u.current)
      if (const NodeState* t = node(id); t && !t->known && !t->has_position && searching.empty()) searching = id;
    const std::size_t placed_slots = searching.empty() || !me->has_heading ? k : k - 1;
    for (std::size_t r = 0; r < ranked.size() && r < placed_slots; ++r) out[i].push_back(ranked[r].second);
    if (!searching.empty() && me->has_heading) out[i].push_back(searching);
    // Nothing worth ranging in view: better its old plan than an idle LiDAR.
    if (out[i].empty()) out[i] = u.current;
    if (out[i].size() > k) out[i].resize(k);
  }

  // Coverage: an estimated (not anchor) unit no full-pose unit measures loses its track first;
  // give it to the placed unit with a full pose that sees it best.
  for (const auto& n : nodes) {
    if (n.known || !n.has_position || covered(out, n.id)) continue;
    double best = std::numeric_limits<double>::infinity();
    std::size_t who = units.size();
    for (std::size_t i = 0; i < units.size(); ++i) {
      const NodeState* me = node(units[i].id);
      if (!me || !me->has_heading || me->id == n.id) continue;
      if (!contains(candidates_of(units[i]), n.id) || !visible(*me, n)) continue;
      // The measuring end's own uncertainty carries into the target's estimate.
      const double score = std::hypot(cost(*me, n), me->sigma_mm);
      if (score < best) best = score, who = i;
    }
    if (who == units.size()) continue;
    auto& list = out[who];
    if (list.size() >= k) list.back() = n.id;  // its worst choice makes way
    else list.push_back(n.id);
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
  auto unplaced_target = [&](const std::vector<std::string>& list) {
    return std::any_of(list.begin(), list.end(), [&](const std::string& id) {
      const NodeState* t = node(id);
      return t && !t->known && !t->has_position;
    });
  };
  std::vector<std::string> searcher_of(units.size());
  for (const auto& n : nodes) {
    if (n.known || n.has_position) continue;
    std::size_t who = units.size();
    for (std::size_t i = 0; i < units.size() && who == units.size(); ++i) {
      const NodeState* me = node(units[i].id);
      if (me && me->has_heading && contains(out[i], n.id)) who = i;  // already searching for it
    }
    if (who == units.size()) {
      auto free_searcher = [&](std::size_t i) {
        const NodeState* me = node(units[i].id);
        return me && me->has_heading && me->id != n.id && !unplaced_target(out[i]) && contains(candidates_of(units[i]), n.id);
      };
      for (const auto& seen : n.ranged)
        for (std::size_t i = 0; i < units.size() && who == units.size(); ++i)
          if (units[i].id == seen && free_searcher(i)) who = i;
      std::size_t pick = units.size();
      std::tuple<double, std::size_t> best{std::numeric_limits<double>::infinity(), 0};
      for (std::size_t i = 0; i < units.size() && who == units.size(); ++i) {
        if (!free_searcher(i)) continue;
        const NodeState* me = node(units[i].id);
        const auto cands = candidates_of(units[i]);
        const auto at = static_cast<std::size_t>(std::find(cands.begin(), cands.end(), n.id) - cands.begin());
        const std::tuple<double, std::size_t> score{me->known ? -1.0 : me->sigma_mm, at};
        if (score < best) best = score, pick = i;
      }
      if (who == units.size()) who = pick;
      if (who == units.size()) continue;
      auto& list = out[who];
      if (list.size() >= k) list.back() = n.id;
      else list.push_back(n.id);
    }
    for (std::size_t j = 0; j < units.size(); ++j)
      if (units[j].id == n.id) searcher_of[j] = units[who].id;
  }
  // The plan of a unit the base cannot place: its searcher first, then the placed nodes of its
  // current plan, then its other placed candidates in the order it lists them. A reading of a
  // placed node fixes its heading as soon as it has a position; until anything is placed it
  // keeps its plan.
  for (std::size_t i = 0; i < units.size(); ++i) {
    const NodeState* me = node(units[i].id);
    if (me && me->has_position) continue;
    std::vector<std::string> list;
    auto add = [&](const std::string& id) {
      const NodeState* t = node(id);
      if (list.size() < k && t && t->has_position && id != units[i].id && !contains(list, id) &&
          contains(candidates_of(units[i]), id))
        list.push_back(id);
    };
    if (!searcher_of[i].empty()) add(searcher_of[i]);
    for (const auto& id : units[i].current) add(id);
    for (const auto& id : candidates_of(units[i])) add(id);
    out[i] = list.empty() ? units[i].current : list;
    if (out[i].size() > k) out[i].resize(k);
  }
  return out;
}

}  // namespace swarmloc::base
