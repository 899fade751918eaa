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

}  // namespace

Solution solve_network(const Problem& problem, const NetworkOptions& options, NetworkTrace* trace) {
  const auto n_units = static_cast<std::uint32_t>(problem.units.size());
  const auto pairs = merged_pairs(problem);

  // incoming[to] = pair indices (by measuring unit order, thanks to the sort); outgoing lookup
  // for the reverse measurement C→K by binary search on the same sorted list.
  std::vector<std::uint32_t> first(problem.node_count() + 1, 0);
  for (const auto& pr : pairs) ++first[pr.to + 1];
  std::partial_sum(first.begin(), first.end(), first.begin());
  auto reverse_of = [&](std::uint32_t from, std::uint32_t to) -> const Observation* {
    // The pair (from → to) lives in the block of `to`.
    auto b = pairs.begin() + first[to];
    auto e = pairs.begin() + first[to + 1];
    auto it = std::lower_bound(b, e, from, [](const Pair& pr, std::uint32_t f) { return pr.from < f; });
    return (it != e && it->from == from) ? &it->z : nullptr;
  };
  // measured_by_unit[k] = units that unit k measured (targets of k's pairs), to find the next
  // wave's candidates.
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

  std::vector<char> is_candidate(n_units, 0);
  std::vector<PairwiseLink> links;
  while (!frontier.empty()) {
    std::vector<std::uint32_t> candidates;
    for (auto k : frontier)
      for (auto c : targets[k])
        if (sol.units[c].resolution != Resolution::full_pose && !is_candidate[c]) {
          is_candidate[c] = 1;
          candidates.push_back(c);
        }
    std::sort(candidates.begin(), candidates.end());
    for (auto c : candidates) is_candidate[c] = 0;
    if (candidates.empty()) break;

    // Without refinement a unit sees only the poses known when the wave started.
    std::vector<char> posed_at_start;
    if (!options.refine_within_wave) {
      posed_at_start.resize(n_units);
      for (std::uint32_t i = 0; i < n_units; ++i)
        posed_at_start[i] = sol.units[i].resolution == Resolution::full_pose;
    }
    std::vector<std::uint32_t> next;
    for (auto c : candidates) {
      links.clear();
      for (auto i = first[c]; i < first[c + 1]; ++i) {
        const auto& pr = pairs[i];
        const bool posed = options.refine_within_wave
                               ? sol.units[pr.from].resolution == Resolution::full_pose
                               : posed_at_start[pr.from] != 0;
        if (!posed) continue;
        const Observation* back = reverse_of(c, pr.from);
        links.push_back({sol.units[pr.from].pose, pr.z,
                         back ? std::optional<Observation>(*back) : std::nullopt});
      }
      auto est = collaborative_pose(links);
      if (!est) continue;
      auto& u = sol.units[c];
      u.pose = est->pose;
      u.resolution = est->orientation_observed ? Resolution::full_pose : Resolution::position_only;
      if (est->orientation_observed) next.push_back(c);
    }
    if (trace) trace->waves.push_back(candidates);
    frontier = std::move(next);
  }

  // Landmarks: eq. 4.35 from each posed measuring unit, fused by eq. 4.41.
  std::vector<geometry::Gaussian2> individual;
  for (std::size_t l = 0; l < problem.landmarks.size(); ++l) {
    const auto node = static_cast<std::uint32_t>(n_units + l);
    individual.clear();
    for (auto i = first[node]; i < first[node + 1]; ++i) {
      const auto& pr = pairs[i];
      if (sol.units[pr.from].resolution != Resolution::full_pose) continue;
      individual.push_back(individual_position(sol.units[pr.from].pose, pr.z));
    }
    if (individual.empty()) continue;
    if (auto x = collaborative_position(individual)) {
      sol.landmarks[l].resolution = Resolution::position_only;
      sol.landmarks[l].position = *x;
    }
  }
  return sol;
}

}  // namespace swarmloc::estimation
