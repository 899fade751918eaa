#include "swarmloc/estimation/network.hpp"

#include <algorithm>
#include <numeric>

#include "swarmloc/estimation/thesis.hpp"

namespace swarmloc::estimation {

namespace {

struct Pair {
  std::uint32_t from;
  std::uint32_t to;
  Observation z;  // merged over repeated samples (eq. 3.5/3.6)
};

// Merges repeated samples of each ordered pair; the result is sorted by (to, from).
std::vector<Pair> merged_pairs(const Problem& p) {
  std::vector<std::uint32_t> order(p.measurements.size());
  std::iota(order.begin(), order.end(), 0u);
  auto key = [&](std::uint32_t i) {
    const auto& m = p.measurements[i];
    return (static_cast<std::uint64_t>(m.to) << 32) | m.from;
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return key(a) < key(b); });
  std::vector<Pair> pairs;
  std::vector<Observation> samples;
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    samples.clear();
    while (j < order.size() && key(order[j]) == key(order[i])) {
      const auto& m = p.measurements[order[j]];
      samples.push_back({m.rho_mm, m.theta_rad, m.sigma_rho_mm, m.sigma_theta_rad});
      ++j;
    }
    const auto& m = p.measurements[order[i]];
    pairs.push_back({m.from, m.to, merge_repeated(samples)});
    i = j;
  }
  return pairs;
}

// The merged pairs by measured node: block `to` holds (from → to) sorted by measuring unit.
struct PairIndex {
  const std::vector<Pair>& pairs;
  std::vector<std::uint32_t> first;  // block of node j: [first[j], first[j + 1])

  PairIndex(const std::vector<Pair>& sorted, std::size_t node_count)
      : pairs(sorted), first(node_count + 1, 0) {
    for (const auto& pr : pairs) ++first[pr.to + 1];
    std::partial_sum(first.begin(), first.end(), first.begin());
  }
  // The reverse measurement from → to, by binary search in the block of `to`.
  [[nodiscard]] const Observation* find(std::uint32_t from, std::uint32_t to) const {
    auto b = pairs.begin() + first[to];
    auto e = pairs.begin() + first[to + 1];
    auto it =
        std::lower_bound(b, e, from, [](const Pair& pr, std::uint32_t f) { return pr.from < f; });
    return (it != e && it->from == from) ? &it->z : nullptr;
  }
};

// The units the frontier measured that have no full pose yet, in index order.
std::vector<std::uint32_t> wave_candidates(const std::vector<std::uint32_t>& frontier,
                                           const std::vector<std::vector<std::uint32_t>>& targets,
                                           const Solution& sol) {
  std::vector<char> is_candidate(sol.units.size(), 0);
  std::vector<std::uint32_t> candidates;
  for (auto k : frontier)
    for (auto c : targets[k])
      if (sol.units[c].resolution != Resolution::full_pose && !is_candidate[c]) {
        is_candidate[c] = 1;
        candidates.push_back(c);
      }
  std::sort(candidates.begin(), candidates.end());
  return candidates;
}

// One wave: each candidate's pose from the posed units that measured it (eq. 4.47–4.49);
// returns those that got a full pose, the next wave's frontier.
std::vector<std::uint32_t> pose_wave(const std::vector<std::uint32_t>& candidates,
                                     const PairIndex& index, const NetworkOptions& options,
                                     Solution& sol) {
  const auto n_units = sol.units.size();
  // Without refinement a unit sees only the poses known when the wave started.
  std::vector<char> posed_at_start;
  if (!options.refine_within_wave) {
    posed_at_start.resize(n_units);
    for (std::uint32_t i = 0; i < n_units; ++i)
      posed_at_start[i] = sol.units[i].resolution == Resolution::full_pose;
  }
  std::vector<std::uint32_t> next;
  std::vector<PairwiseLink> links;
  for (auto c : candidates) {
    links.clear();
    for (auto i = index.first[c]; i < index.first[c + 1]; ++i) {
      const auto& pr = index.pairs[i];
      const bool posed = options.refine_within_wave
                             ? sol.units[pr.from].resolution == Resolution::full_pose
                             : posed_at_start[pr.from] != 0;
      if (!posed) continue;
      const Observation* back = index.find(c, pr.from);
      links.push_back(
          {sol.units[pr.from].pose, pr.z, back ? std::optional<Observation>(*back) : std::nullopt});
    }
    auto est = collaborative_pose(links);
    if (!est) continue;
    auto& u = sol.units[c];
    u.pose = est->pose;
    u.resolution = est->orientation_observed ? Resolution::full_pose : Resolution::position_only;
    if (est->orientation_observed) next.push_back(c);
  }
  return next;
}

// Landmarks: eq. 4.35 from each posed measuring unit, fused by eq. 4.41.
void place_landmarks(const Problem& problem, const PairIndex& index, Solution& sol) {
  const auto n_units = static_cast<std::uint32_t>(problem.units.size());
  std::vector<geometry::Gaussian2> individual;
  for (std::size_t l = 0; l < problem.landmarks.size(); ++l) {
    const auto node = static_cast<std::uint32_t>(n_units + l);
    individual.clear();
    for (auto i = index.first[node]; i < index.first[node + 1]; ++i) {
      const auto& pr = index.pairs[i];
      if (sol.units[pr.from].resolution != Resolution::full_pose) continue;
      individual.push_back(individual_position(sol.units[pr.from].pose, pr.z));
    }
    if (individual.empty()) continue;
    if (auto x = collaborative_position(individual)) {
      sol.landmarks[l].resolution = Resolution::position_only;
      sol.landmarks[l].position = *x;
    }
  }
}

}  // namespace

Solution solve_network(const Problem& problem, const NetworkOptions& options, NetworkTrace* trace) {
  const auto n_units = static_cast<std::uint32_t>(problem.units.size());
  const auto pairs = merged_pairs(problem);
  const PairIndex index(pairs, problem.node_count());
  // targets[k] = units that unit k measured, to find the next wave's candidates.
  std::vector<std::vector<std::uint32_t>> targets(n_units);
  for (const auto& pr : pairs)
    if (pr.to < n_units) targets[pr.from].push_back(pr.to);

  Solution sol;
  sol.units.resize(n_units);
  sol.landmarks.resize(problem.landmarks.size());
  std::vector<std::uint32_t> frontier;
  for (std::uint32_t i = 0; i < n_units; ++i) {
    if (!problem.units[i].pose) continue;
    sol.units[i].resolution = Resolution::full_pose;
    sol.units[i].pose = *problem.units[i].pose;
    frontier.push_back(i);
  }
  while (!frontier.empty()) {
    const auto candidates = wave_candidates(frontier, targets, sol);
    if (candidates.empty()) break;
    frontier = pose_wave(candidates, index, options, sol);
    if (trace) trace->waves.push_back(candidates);
  }
  place_landmarks(problem, index, sol);
  return sol;
}

}  // namespace swarmloc::estimation
