// Checks a Problem before any estimator sees it. Errors name the offending field the way the
// JSON contract spells it ("measurements[3].sigma_rho: must be > 0, got -1").
#pragma once

#include "swarmloc/estimation/problem.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::estimation {

// Ids non-empty and unique over units and landmarks; known poses and covariances finite, the
// covariances symmetric positive semi-definite; every measurement's indices in range with
// from ≠ to, ρ > 0, σρ > 0, σθ > 0, all finite.
[[nodiscard]] hal::Status validate(const Problem& problem);

}  // namespace swarmloc::estimation
