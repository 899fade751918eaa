#include "swarmloc/timesync/link_trial.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace swarmloc::timesync {

LinkTrialResult run_link_trial(const LinkTrialSpec& spec, const ClockSyncConfig& config) {
  ClockSync sync(config);
  LinkTrialResult r;
  std::mt19937_64 rng(spec.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double rate = 1.0 + spec.drift_ppm * 1e-6;
  // Trial time τ is true time; the client reads c(τ) = τ·rate, the reference ref(τ) = τ + offset
  // (+ step after step_at_s).
  auto client = [&](double tau) { return tau * rate; };
  auto reference = [&](double tau) {
    return tau + spec.offset_s + (spec.step_at_s && tau >= *spec.step_at_s ? spec.step_s : 0.0);
  };
  auto leg = [&](bool forward) {
    double d = spec.min_leg_s;
    if (spec.one_sided)
      d += forward ? 2.0 * spec.leg_jitter_s * unit(rng) : 0.0;
    else
      d += spec.leg_jitter_s * unit(rng);
    return d;
  };
  for (double tau = spec.pace.fast_s; tau < spec.duration_s; tau += spec.pace.next_s(sync)) {
    if (sync.synced()) {
      const double c = client(tau);
      r.errors_s.push_back(*sync.to_reference(c) - reference(tau));
      if (!r.synced_after_s) r.synced_after_s = tau;
    }
    double fwd = leg(true), back = leg(false);
    if (spec.outlier_fraction > 0 && unit(rng) < spec.outlier_fraction)
      (unit(rng) < 0.5 ? fwd : back) += spec.outlier_s;
    SyncSample s;
    s.t1 = client(tau);
    s.t2 = reference(tau + fwd);
    s.t3 = reference(tau + fwd + spec.hold_s);
    s.t4 = client(tau + fwd + spec.hold_s + back);
    (void)sync.add(s);
  }
  r.accepted = sync.accepted;
  r.rejected = sync.rejected;
  r.steps = sync.steps;
  return r;
}

double abs_quantile(std::vector<double> errors, double q) {
  if (errors.empty()) return 0.0;
  for (auto& e : errors) e = std::abs(e);
  const auto k =
      std::min(errors.size() - 1, static_cast<std::size_t>(q * static_cast<double>(errors.size())));
  std::nth_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(k), errors.end());
  return errors[k];
}

}  // namespace swarmloc::timesync
