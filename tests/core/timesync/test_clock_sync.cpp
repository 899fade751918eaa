// ClockSync alone: offset and drift from two-way exchanges on a modelled link.
#include <catch2/catch.hpp>

#include "swarmloc/timesync/clock_sync.hpp"
#include "swarmloc/timesync/link_trial.hpp"

using namespace swarmloc::timesync;

TEST_CASE(
    "20 ms +- 10 ms round trips and a 100 ppm crystal: the 95th percentile error stays under 1 "
    "ms") {
  LinkTrialSpec spec;  // 5 + U[0,10) ms each leg, 100 ppm, an exchange every 2 s, 30 min
  const auto r = run_link_trial(spec);
  REQUIRE(r.synced_after_s);
  CHECK(*r.synced_after_s <= 5.0);  // 8 samples at the fast period (some rejected), then one period
  REQUIRE(r.errors_s.size() > 800);
  INFO("median " << abs_quantile(r.errors_s, 0.5) * 1e3 << " ms, p95 "
                 << abs_quantile(r.errors_s, 0.95) * 1e3 << " ms");
  CHECK(abs_quantile(r.errors_s, 0.95) <= 1e-3);
  CHECK(abs_quantile(r.errors_s, 0.5) <= 0.3e-3);
  CHECK(r.rejected > 0);  // the percentile filter is at work
}

TEST_CASE(
    "the drift is fitted: without it a 100 ppm clock would be 0.2 ms off after every 2 s period") {
  ClockSync sync;
  LinkTrialSpec spec;
  spec.drift_ppm = 100;
  spec.leg_jitter_s = 0.0005;
  // Feed the same exchanges run_link_trial would, then read the drift off the fit.
  const double rate = 1.0 + 100e-6;
  for (int i = 1; i < 100; ++i) {
    const double tau = 2.0 * i;
    SyncSample s{tau * rate, tau + 3600 + 0.005, tau + 3600 + 0.0055, (tau + 0.0105) * rate};
    (void)sync.add(s);
  }
  REQUIRE(sync.synced());
  // reference = client/rate + 3600: d(offset)/d(client) = 1/rate − 1 ≈ −100 ppm.
  CHECK(sync.drift_ppm() == Approx(-100.0).margin(1.0));
  const double c = 250.0 * rate;
  CHECK(*sync.to_reference(c) == Approx(250.0 + 3600).margin(1e-5));
}

TEST_CASE("a client hours ahead of the reference is the same arithmetic as one behind") {
  LinkTrialSpec spec;
  spec.offset_s = -7200.0;
  spec.drift_ppm = -80.0;
  const auto r = run_link_trial(spec);
  CHECK(abs_quantile(r.errors_s, 0.95) <= 1e-3);
}

TEST_CASE("asymmetric jitter (all of it on one leg): the minimum-delay samples bound the error") {
  LinkTrialSpec spec;
  spec.one_sided = true;
  const auto r = run_link_trial(spec);
  INFO("p95 " << abs_quantile(r.errors_s, 0.95) * 1e3 << " ms");
  // One-sided queueing biases every sample by half its excess delay; keeping the low-delay half
  // and weighting by the excess keeps that bias within a tenth of the jitter (2 x 10 ms here).
  CHECK(abs_quantile(r.errors_s, 0.95) <= 2e-3);
}

TEST_CASE("outlier round trips (one leg held 200 ms) are rejected, not averaged in") {
  LinkTrialSpec spec;
  spec.outlier_fraction = 0.2;
  const auto r = run_link_trial(spec);
  CHECK(r.rejected >= r.accepted / 4);
  CHECK(abs_quantile(r.errors_s, 0.95) <= 1e-3);
}

TEST_CASE(
    "a step of the reference clock (a base restarted elsewhere) is followed after step_confirm "
    "samples") {
  LinkTrialSpec spec;
  spec.step_at_s = 300.0;
  spec.step_s = -5000.0;
  const auto r = run_link_trial(spec);
  CHECK(r.steps == 1);
  // Refitted: the error is back under 1 ms (95 %) over the last 10 minutes of the trial.
  std::vector<double> tail(r.errors_s.end() - 300, r.errors_s.end());
  CHECK(abs_quantile(tail, 0.95) <= 1e-3);
}

TEST_CASE(
    "a sample whose times run backwards is refused, and nothing is synced before min_samples") {
  ClockSync sync;
  CHECK(sync.add({10.0, 20.0, 20.001, 9.0}) == SampleVerdict::rejected_invalid);  // t4 < t1
  CHECK(sync.add({10.0, 20.0, 19.0, 10.1}) == SampleVerdict::rejected_invalid);   // t3 < t2
  CHECK_FALSE(sync.has_fit());
  CHECK_FALSE(sync.to_reference(10.0));
  for (int i = 0; i < 7; ++i)
    CHECK(sync.add({10.0 + i, 20.005 + i, 20.006 + i, 10.011 + i}) == SampleVerdict::accepted);
  CHECK(sync.has_fit());
  CHECK_FALSE(sync.synced());  // 7 of min_samples 8
  CHECK(sync.add({17.0, 27.005, 27.006, 17.011}) == SampleVerdict::accepted);
  CHECK(sync.synced());
  CHECK(*sync.to_reference(15.0) == Approx(25.0).margin(1e-6));
  CHECK(*sync.to_client(*sync.to_reference(15.0)) == Approx(15.0).margin(1e-9));
  sync.reset();
  CHECK_FALSE(sync.synced());
}
