// Checks a Problem before any estimator sees it. Errors name the offending field the way the
// JSON contract spells it ("measurements[3].sigma_rho: must be > 0, got -1").
#pragma once

#include <cstddef>

#include "swarmloc/estimation/problem.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::estimation {

// The largest problem any path accepts (`swarmloc estimate`, `accuracy --input`, the base
// station's solve): a size limit, not a time budget, so a result never depends on the machine's
// speed. 10 000 nodes and 40 000 measurements take the joint plugin 3.5 s on a 2-core build
// machine and the gaussian one 17 ms; 100 000 units did not finish in 60 s.
inline constexpr std::size_t kMaxNodes = 10'000;          // units + landmarks
inline constexpr std::size_t kMaxMeasurements = 100'000;  // readings in one problem

// Ids non-empty and unique over units and landmarks; known poses and covariances finite, the
// covariances symmetric positive semi-definite; every measurement's indices in range with
// from ≠ to, ρ > 0, σρ > 0, σθ > 0, all finite; at most kMaxNodes nodes and kMaxMeasurements
// measurements.
[[nodiscard]] hal::Status validate(const Problem& problem);

// The size limit alone, for a reader that can check it before parsing every element.
[[nodiscard]] hal::Status check_size(std::size_t nodes, std::size_t measurements);

}  // namespace swarmloc::estimation
