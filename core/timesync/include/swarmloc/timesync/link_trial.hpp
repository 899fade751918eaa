// ClockSync on a modelled link, for its tests and its accuracy benchmark: a client clock
// offset and drifting from the reference, exchanges every period over legs with random delay,
// a share of them delayed far more (a retransmission, a busy broker), optionally a step of the
// reference clock (a base restarted on another machine). Exchanges come at the pace the unit's
// client sends them (ExchangePace); the error is read just before each exchange once synced,
// where the fit has extrapolated longest.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "swarmloc/timesync/clock_sync.hpp"

namespace swarmloc::timesync {

struct LinkTrialSpec {
  double offset_s = 3600.0;       // reference − client at the start
  double drift_ppm = 100.0;       // client clock rate error
  double min_leg_s = 0.005;       // each leg's fixed delay
  double leg_jitter_s = 0.010;    // + uniform [0, this) on each leg ...
  bool one_sided = false;         // ... or all of 2x this on the client->reference leg only
  double outlier_fraction = 0.0;  // exchanges whose one leg is delayed by outlier_s more
  double outlier_s = 0.2;
  double hold_s = 0.0005;  // reference's time between receive and reply
  ExchangePace pace;       // as InBandTimeSync asks
  double duration_s = 1800.0;
  std::optional<double> step_at_s;  // the reference clock jumps by step_s at this time
  double step_s = 0.0;
  std::uint64_t seed = 1;
};

struct LinkTrialResult {
  std::vector<double> errors_s;          // estimate − truth before each exchange, once synced
  std::optional<double> synced_after_s;  // trial time of the first synced reading
  std::uint64_t accepted = 0, rejected = 0, steps = 0;
};

LinkTrialResult run_link_trial(const LinkTrialSpec& spec, const ClockSyncConfig& config = {});

// The q-quantile (0..1) of |errors|, s.
double abs_quantile(std::vector<double> errors, double q);

}  // namespace swarmloc::timesync
