// The network solve of thesis Fig. 3.1: units with known poses localise the others in turn
// through the measurement graph, with the equations of Chapter 4.
//
// Order (deterministic, documented in docs/estimation.md):
//  1. Repeated measurements of one ordered pair are merged first (eq. 3.5/3.6).
//  2. Waves. Wave 1's candidates are the not-yet-posed units measured by a known unit; wave
//     k+1's are those measured by a unit that got its full pose in wave k. Candidates are
//     visited in input order. Each is estimated by collaborative_pose (eq. 4.54/4.56) from
//     every unit with a full pose that measured it — including, with refine_within_wave, the
//     candidates of the same wave visited before it ("S3 improved with S2"). A unit that
//     already has a full pose is never revisited, so no estimate feeds back into its source.
//  3. A candidate none of whose posed measurers it measured back gets a position only
//     (φ unobservable) and is retried in later waves when new posed measurers appear.
//  4. Landmarks are placed last from every posed unit that measured them (eq. 4.35, 4.41).
//  5. Whatever is left has no usable path to a known unit: unresolved.
// Note: fusing estimates that share an ancestor as if independent is the thesis' scheme; its
// covariances are over-confident in deep networks (docs/estimators.md). The joint plugin is the
// fix.
#pragma once

#include <cstdint>
#include <vector>

#include "swarmloc/estimation/problem.hpp"

namespace swarmloc::estimation {

struct NetworkOptions {
  // Let units of one wave use the ones visited before them in the same wave (Fig. 3.1).
  bool refine_within_wave = true;
};

// Which units each wave estimated, in visiting order (for tests, logs and docs).
struct NetworkTrace {
  std::vector<std::vector<std::uint32_t>> waves;
};

// Precondition: validate(problem) passed.
[[nodiscard]] Solution solve_network(const Problem& problem, const NetworkOptions& options = {},
                                     NetworkTrace* trace = nullptr);

}  // namespace swarmloc::estimation
