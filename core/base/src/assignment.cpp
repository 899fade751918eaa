#include "swarmloc/base/assignment.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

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
                                                     const std::vector<NodeState>& nodes,
                                                     const AssignmentConfig& c) {
  const auto k = static_cast<std::size_t>(c.targets_per_unit);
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
  auto visible = [&](const NodeState& a, const NodeState& b) {
    const double d = std::hypot(b.x_mm - a.x_mm, b.y_mm - a.y_mm);
    if (d < c.min_range_mm || d > c.max_range_mm) return false;
    for (const auto& o : nodes)
      if (o.has_position && o.id != a.id && o.id != b.id &&
          sight_blocked(a.x_mm, a.y_mm, b.x_mm, b.y_mm, o.x_mm, o.y_mm, c.clearance_mm))
        return false;
    return true;
  };
  auto cost = [&](const NodeState& a, const NodeState& b) {
    const double d = std::hypot(b.x_mm - a.x_mm, b.y_mm - a.y_mm);
    // DESIGN.md §6: the LIDAR-Lite's σ ≈ 2.5 cm below 5 m grows to ~10 cm beyond (at 8 m here).
    const double s_rho = c.sigma_rho_mm * (1.0 + 3.0 * std::clamp((d - 5000.0) / 3000.0, 0.0, 1.0));
    const double sm2 = s_rho * s_rho + std::pow(c.sigma_theta_rad * d, 2);
    return std::sqrt(sm2 + b.sigma_mm * b.sigma_mm);
  };

  std::vector<std::vector<std::string>> out(units.size());
  for (std::size_t i = 0; i < units.size(); ++i) {
    const AssignedUnit& u = units[i];
    const NodeState* me = node(u.id);
    if (!me || !me->has_position) {
      out[i] = u.current;  // nothing to reason from: keep what it does
      if (out[i].size() > k) out[i].resize(k);
      continue;
    }
    std::vector<std::pair<double, std::string>> ranked;
    for (const auto& id : candidates_of(u)) {
      const NodeState* t = node(id);
      if (!t || !t->has_position || id == u.id || !visible(*me, *t)) continue;
      double score = cost(*me, *t);
      if (std::find(u.current.begin(), u.current.end(), id) != u.current.end()) score *= c.hysteresis;
      ranked.emplace_back(score, id);
    }
    std::sort(ranked.begin(), ranked.end());
    // A search for a unit the base cannot place yet goes on until it is found (or times out
    // in the runtime and the coverage pass below hands it on).
    std::string searching;
    for (const auto& id : u.current)
      if (const NodeState* t = node(id); t && !t->known && !t->has_position && searching.empty()) searching = id;
    const std::size_t placed_slots = searching.empty() ? k : k - 1;
    for (std::size_t r = 0; r < ranked.size() && r < placed_slots; ++r) out[i].push_back(ranked[r].second);
    if (!searching.empty() && me->has_heading) out[i].push_back(searching);
    // Nothing placeable in view: better its old plan than an idle LiDAR.
    if (out[i].empty()) out[i] = u.current;
    if (out[i].size() > k) out[i].resize(k);
  }

  // Coverage: an estimated (not anchor) unit nobody measures loses its track first; give it to
  // the placed unit with a full pose that sees it best.
  for (const auto& n : nodes) {
    if (n.known || !n.has_position) continue;
    bool covered = false;
    for (const auto& list : out) covered = covered || std::find(list.begin(), list.end(), n.id) != list.end();
    if (covered) continue;
    double best = std::numeric_limits<double>::infinity();
    std::size_t who = units.size();
    for (std::size_t i = 0; i < units.size(); ++i) {
      const NodeState* me = node(units[i].id);
      if (!me || !me->has_heading || me->id == n.id) continue;
      const auto cands = candidates_of(units[i]);
      if (std::find(cands.begin(), cands.end(), n.id) == cands.end() || !visible(*me, n)) continue;
      // The measuring end's own uncertainty carries into the target's estimate.
      const double score = std::hypot(cost(*me, n), me->sigma_mm);
      if (score < best) best = score, who = i;
    }
    if (who == units.size()) continue;
    auto& list = out[who];
    if (list.size() >= k) list.back() = n.id;  // its worst choice makes way
    else list.push_back(n.id);
  }

  // Bootstrap: a unit the base cannot place gets a track only when a placed unit with a full
  // pose measures it (its own readings need its heading). Where it is nobody knows, but a
  // search sweep finds it within range: each such unit nobody looks for is handed to a placed
  // unit not already searching, anchors first (exact poses), then the best-known.
  auto unplaced_target = [&](const std::vector<std::string>& list) {
    return std::any_of(list.begin(), list.end(), [&](const std::string& id) {
      const NodeState* t = node(id);
      return t && !t->known && !t->has_position;
    });
  };
  for (const auto& n : nodes) {
    if (n.known || n.has_position) continue;
    bool covered = false;
    for (const auto& list : out) covered = covered || std::find(list.begin(), list.end(), n.id) != list.end();
    if (covered) continue;
    std::size_t who = units.size();
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < units.size(); ++i) {
      const NodeState* me = node(units[i].id);
      if (!me || !me->has_heading || me->id == n.id || unplaced_target(out[i])) continue;
      const auto cands = candidates_of(units[i]);
      if (std::find(cands.begin(), cands.end(), n.id) == cands.end()) continue;
      const double score = me->known ? -1.0 : me->sigma_mm;
      if (score < best) best = score, who = i;
    }
    if (who == units.size()) continue;
    auto& list = out[who];
    if (list.size() >= k) list.back() = n.id;
    else list.push_back(n.id);
  }
  return out;
}

}  // namespace swarmloc::base
