// The offset and drift of one clock to a reference, from two-way exchanges (NTP's on-wire
// scheme, RFC 5905 §8): the client sends at t1 (its clock), the server receives at t2 and
// replies at t3 (the reference clock), the client receives at t4. Then
//     offset θ = ((t2 − t1) + (t3 − t4)) / 2      reference − client, at the client's (t1+t4)/2
//     delay  δ = (t4 − t1) − (t3 − t2)             the round trip spent on the network
// and θ is off by at most δ/2 (all of δ on one leg), by (δ_fwd − δ_back)/2 in general. So:
//   - a sample whose round trip is above a running percentile of the recent round trips is
//     rejected (queueing delay is what makes legs unequal; NTP's clock filter keeps the
//     minimum-delay sample for the same reason);
//   - the accepted ones are fitted with θ(t) = a + b·(t − t_ref), weighted by how little of
//     their round trip exceeds the smallest in the window, with a prior on b of a crystal's
//     tolerance, so a ±100 ppm crystal (b) is carried between exchanges instead of showing as
//     a 0.2 ms/2 s ramp;
//   - an accepted sample that is further off the fit than its own δ/2 bound allows, several
//     times in a row, means the reference stepped (a base restarted on another clock): the fit
//     starts again from those samples.
// Pure arithmetic on seconds, no clock and no transport: the unit's client (swarm_time.hpp)
// and the tests feed it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>

namespace swarmloc::timesync {

struct SyncSample {
  double t1 = 0, t2 = 0, t3 = 0, t4 = 0;  // t1, t4 client clock; t2, t3 reference clock (s)
  [[nodiscard]] double offset() const { return ((t2 - t1) + (t3 - t4)) / 2.0; }
  [[nodiscard]] double delay() const { return (t4 - t1) - (t3 - t2); }
  [[nodiscard]] double midpoint() const { return (t1 + t4) / 2.0; }
};

struct ClockSyncConfig {
  std::size_t window = 128;        // accepted samples kept in the fit ...
  double window_s = 600.0;         // ... none older than this (client clock)
  std::size_t rtt_history = 32;    // round trips (accepted or not) the percentile is taken over
  double rtt_percentile = 0.5;     // accept a sample whose δ is at most this quantile of them
  std::size_t min_samples = 8;     // accepted samples before synced()
  double drift_prior_ppm = 100.0;  // 1-sigma prior of the drift (a crystal's tolerance)
  double sample_floor_s = 0.3e-3;  // a sample's weight is 1/(floor² + excess delay²/12)
  double step_slack_s = 0.002;     // beyond δ/2 + 4σ + this off the fit, a sample disagrees
  int step_confirm = 3;            // consecutive disagreeing samples that mean a step
};

// rejected_outlier: off the fit beyond its δ/2 bound (one of step_confirm before a step).
enum class SampleVerdict : std::uint8_t {
  accepted,
  rejected_delay,
  rejected_invalid,
  rejected_outlier,
  step
};

class ClockSync {
 public:
  explicit ClockSync(ClockSyncConfig config = {}) : config_(config) {}

  SampleVerdict add(const SyncSample& s);
  void reset();

  [[nodiscard]] bool synced() const {
    return fit_.has_value() && samples_.size() >= config_.min_samples;
  }
  [[nodiscard]] bool has_fit() const { return fit_.has_value(); }
  // Reference time of a client time, and back (nullopt before the first accepted sample).
  [[nodiscard]] std::optional<double> to_reference(double client_s) const;
  [[nodiscard]] std::optional<double> to_client(double reference_s) const;
  // The fitted offset (reference − client) at `client_s`, its 1-sigma, the drift (ppm).
  [[nodiscard]] double offset_at(double client_s) const;
  [[nodiscard]] double sigma_at(double client_s) const;
  [[nodiscard]] double drift_ppm() const { return fit_ ? fit_->b * 1e6 : 0.0; }
  [[nodiscard]] std::size_t samples() const { return samples_.size(); }
  [[nodiscard]] std::optional<double> newest_accepted() const;  // its client time (midpoint)
  [[nodiscard]] double newest_delay() const { return newest_delay_; }

  std::uint64_t accepted = 0, rejected = 0, steps = 0;

 private:
  struct Fit {
    double a = 0, b = 0, t_ref = 0;
    double var_a = 0, var_b = 0, cov_ab = 0;
  };
  void refit();
  [[nodiscard]] double predict(double client_s) const {
    return fit_->a + fit_->b * (client_s - fit_->t_ref);
  }

  ClockSyncConfig config_;
  std::deque<SyncSample> samples_;  // accepted, oldest first
  std::deque<double> delays_;       // every valid sample's δ, oldest first
  std::deque<SyncSample> disagreeing_;
  std::optional<Fit> fit_;
  double newest_delay_ = 0;
};

// When to ask again: every `fast_s` until synced, every `warmup_s` until the fit holds
// `warmup_samples` (the drift is learnt from them: on a 20 +- 10 ms link this halves the error of
// the first minute), then every `steady_s`.
struct ExchangePace {
  double fast_s = 0.1;
  double warmup_s = 0.5;
  std::size_t warmup_samples = 64;
  double steady_s = 2.0;
  [[nodiscard]] double next_s(const ClockSync& sync) const {
    if (!sync.synced()) return fast_s;
    return sync.samples() < warmup_samples ? warmup_s : steady_s;
  }
};

}  // namespace swarmloc::timesync
