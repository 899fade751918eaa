// Robust losses on whitened residuals r (residual / σ), shared by the least-squares plugins
// (joint, smoother): ρ(r) = r² near 0, growing slower beyond the scale k so that an outlier (a
// missed-landmark range, a reading of the wrong unit) pulls less than a good reading.
#pragma once

#include <cmath>
#include <string>

namespace swarmloc::plugin_common {

enum class Loss { kNone, kHuber, kCauchy };

inline double robust_cost(Loss loss, double k, double r) {
  const double a = std::abs(r);
  switch (loss) {
    case Loss::kNone:
      return r * r;
    case Loss::kHuber:
      return a <= k ? r * r : 2.0 * k * a - k * k;
    case Loss::kCauchy:
      return k * k * std::log1p(r * r / (k * k));
  }
  return r * r;
}

// IRLS weight w(r) = ρ'(r) / 2r for the costs above (ρ(r) = r² near 0).
inline double robust_weight(Loss loss, double k, double r) {
  const double a = std::abs(r);
  switch (loss) {
    case Loss::kNone:
      return 1.0;
    case Loss::kHuber:
      return a <= k ? 1.0 : k / a;
    case Loss::kCauchy:
      return 1.0 / (1.0 + r * r / (k * k));
  }
  return 1.0;
}

// "none", "huber" or "cauchy" into `loss`; false for anything else.
inline bool parse_loss(const std::string& name, Loss& loss) {
  if (name == "none") return loss = Loss::kNone, true;
  if (name == "huber") return loss = Loss::kHuber, true;
  if (name == "cauchy") return loss = Loss::kCauchy, true;
  return false;
}

}  // namespace swarmloc::plugin_common
