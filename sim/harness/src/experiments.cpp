// Scenario runners: the thesis experiments through the full simulated stack.
#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <mutex>
#include <numeric>
#include <set>
#include <thread>

#include "swarmloc/harness/harness.hpp"
#include "swarmloc/harness/scoring.hpp"

namespace swarmloc::harness {

namespace {

using hal::ErrorKind;
using namespace std::chrono_literals;
using transport::Measurement;

hal::Duration secs(double s) {
  return std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double>(s));
}

// The records one independent part of a run (a trial, a speed) produces, merged in order; each
// experiment's part adds its own results.
struct Part {
  std::vector<sim::EstimateRecord> estimates;
  std::vector<sim::MeasurementRecord> measurements;
  std::vector<sim::UnitMarker> markers;
  std::vector<sim::InterCalibrationRow> rows;
  std::map<std::string, std::vector<Eigen::Vector2d>> paths;
  RunSummary summary;
  std::optional<hal::Error> error;
};

// Runs fn(i) for i in [0, n) on up to `threads` threads; parts come back in index order.
template <class P>
std::vector<P> run_parts(std::size_t n, int threads, const std::function<P(std::size_t)>& fn) {
  std::vector<P> parts(n);
  const auto workers = static_cast<std::size_t>(std::max(1, threads));
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t i; (i = next++) < n;) parts[i] = fn(i);
  };
  std::vector<std::thread> pool;
  for (std::size_t w = 1; w < std::min(workers, n); ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  return parts;
}

template <class P>
void merge(sim::Report& report, std::vector<P>& parts, RunSummary& total) {
  for (auto& p : parts) {
    for (auto& e : p.estimates) report.add(std::move(e));
    for (auto& m : p.measurements) report.add(std::move(m));
    for (auto& m : p.markers) report.add(std::move(m));
    for (auto& r : p.rows) report.add(std::move(r));
    for (auto& [k, v] : p.paths) report.add_truth_path(k, std::move(v));
    total.simulated_s += p.summary.simulated_s;
    total.measurements += p.summary.measurements;
    total.frames += p.summary.frames;
    total.duplicates += p.summary.duplicates;
    total.missing += p.summary.missing;
    total.faults.insert(total.faults.end(), p.summary.faults.begin(), p.summary.faults.end());
    total.sync_errors_s.insert(total.sync_errors_s.end(), p.summary.sync_errors_s.begin(),
                               p.summary.sync_errors_s.end());
    total.measurements_unsynced += p.summary.measurements_unsynced;
    total.retransmitted += p.summary.retransmitted;
  }
}

template <class P>
std::optional<hal::Error> first_error(const std::vector<P>& parts) {
  for (const auto& p : parts)
    if (p.error) return p.error;
  return std::nullopt;
}

HarnessOptions harness_options(const sim::Scenario& sc, const RunOptions& o, std::uint64_t seed) {
  HarnessOptions h;
  static_cast<StackOptions&>(h) = o;
  h.seed = seed;
  if (o.window_s > 0) h.window_s = o.window_s;
  h.deployment = o.deployment ? *o.deployment : sc.deployment;
  h.faults = sc.faults;  // the scenario's, then the run's (swarmloc sim --faults)
  h.faults.insert(h.faults.end(), o.faults.begin(), o.faults.end());
  return h;
}

sim::MeasurementRecord record_of(const sim::World& world, const std::string& trial,
                                 const Measurement& m) {
  sim::MeasurementRecord r;
  r.trial = trial;
  r.from = m.header.unit;
  r.to = m.target;
  r.t = world.time_s();
  r.rho = m.rho;
  r.theta = m.theta;
  r.sigma_rho = m.sigma_rho;
  r.sigma_theta = m.sigma_theta;
  const auto p = world.unit_pose(m.header.unit);
  const auto q = world.landmark_position(m.target);
  if (p && q) {
    r.true_rho = geometry::distance(p->position(), *q);
    r.true_theta = geometry::wrap_angle(geometry::bearing(p->position(), *q) - p->phi_rad);
  }
  return r;
}

// The landmark estimate of `id` in a solution, if resolved.
std::optional<geometry::Gaussian2> landmark_estimate(const estimation::Problem& p,
                                                     const estimation::Solution& s,
                                                     const std::string& id) {
  for (std::size_t i = 0; i < p.landmarks.size(); ++i)
    if (p.landmarks[i].id == id && s.landmarks[i].resolution != estimation::Resolution::unresolved)
      return s.landmarks[i].position;
  for (std::size_t i = 0; i < p.units.size(); ++i)
    if (p.units[i].id == id && s.units[i].resolution != estimation::Resolution::unresolved)
      return s.units[i].pose.position();
  return std::nullopt;
}

std::optional<estimation::UnitEstimate> unit_estimate(const estimation::Problem& p,
                                                      const estimation::Solution& s,
                                                      const std::string& id) {
  for (std::size_t i = 0; i < p.units.size(); ++i)
    if (p.units[i].id == id && s.units[i].resolution != estimation::Resolution::unresolved)
      return s.units[i];
  return std::nullopt;
}

sim::EstimateRecord estimate_record(std::string trial, std::string group, std::string estimator,
                                    std::string target, double t, Eigen::Vector2d truth,
                                    const geometry::Gaussian2& g, double range) {
  sim::EstimateRecord r;
  r.trial = std::move(trial);
  r.group = std::move(group);
  r.estimator = std::move(estimator);
  r.target = std::move(target);
  r.t = t;
  r.truth = truth;
  r.estimate = {g.mean.x(), g.mean.y()};
  r.cov = {g.cov(0, 0), g.cov(0, 1), g.cov(1, 0), g.cov(1, 1)};
  r.range_mm = range;
  return r;
}

void add_markers(const sim::World& world, const std::string& trial, Part& part) {
  for (const auto& u : world.units())
    part.markers.push_back({trial, u.id, *world.unit_pose(u.id), u.known});
}

RunSummary summarize(Harness& h, const sim::World& world) {
  RunSummary s;
  s.simulated_s = world.time_s();
  for (const auto& id : h.unit_ids()) {
    s.measurements += h.runtime(id).stats().measurements;
    s.frames += h.runtime(id).stats().frames;
  }
  const auto totals = h.base().sequences().totals();
  s.duplicates = totals.duplicates;
  s.missing = totals.missing;
  s.faults = h.fault_records();
  s.sync_errors_s = h.sync_errors().all;
  s.measurements_unsynced = h.runtime_totals().measurements_unsynced;
  s.retransmitted = h.retransmitted();
  return s;
}

// ---- report.json values -----------------------------------------------------------------------

// report.json's per-unit, per-trial and per-speed maps carry six significant digits (fmt's
// "{:.6g}") and time_sync's errors four decimals ("{:.4f}"), always as JSON numbers with a
// fraction, whole or not (docs/cli.md, "JSON conventions"). A non-finite value stays a number
// here: the Report writes it as null and names it under "non_finite".
double printed(double v, fmt::string_view spec = "{:.6g}") {
  if (!std::isfinite(v)) return v;
  return std::stod(fmt::format(fmt::runtime(spec), v));
}

using Values = std::map<std::string, double>;

nlohmann::json printed(const Values& m) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, v] : m) j[k] = printed(v);
  return j;
}

// Counts go to report.json as JSON integers.
std::uint64_t count(std::uint64_t n) {
  return n;
}

// §5.1: the median over grid positions within the working range of each estimator's RMSE (% of
// the range).
struct StationaryResult {
  Values individual_rmse_pct;  // by unit
  std::optional<double> collaborative_rmse_pct;
  Values collaborative_rmse_pct_by_trial;
};

void to_json(nlohmann::json& j, const StationaryResult& r) {
  j = {{"individual_rmse_pct", printed(r.individual_rmse_pct)},
       {"collaborative_rmse_pct_by_trial", printed(r.collaborative_rmse_pct_by_trial)}};
  if (r.collaborative_rmse_pct) j["collaborative_rmse_pct"] = *r.collaborative_rmse_pct;
}

// §5.3: the unknown unit's pose error from all its measurements, by trial.
struct InterCalibrationResult {
  Values position_error_mm, orientation_error_rad;
};

void to_json(nlohmann::json& j, const InterCalibrationResult& r) {
  j = {{"position_error_mm", printed(r.position_error_mm)},
       {"orientation_error_rad", printed(r.orientation_error_rad)}};
}

// §5.2: the share of 1 s bins with a tracked estimate, by speed ("100") and by speed and unit
// ("100.S1"), and each unit's largest range it tracked at.
struct TrackingResult {
  Values tracked_fraction, tracked_fraction_by_unit, max_tracked_range_mm;
};

void to_json(nlohmann::json& j, const TrackingResult& r) {
  j = {{"tracked_fraction", printed(r.tracked_fraction)},
       {"tracked_fraction_by_unit", printed(r.tracked_fraction_by_unit)},
       {"max_tracked_range_mm", printed(r.max_tracked_range_mm)}};
}

// Every estimate of the run against its truth.
struct Score {
  std::optional<double> position_rmse_mm;  // none without estimates
  std::size_t estimates = 0;
};

Score score(const std::vector<sim::EstimateRecord>& estimates) {
  double se = 0;
  for (const auto& r : estimates)
    se += std::pow(r.estimate.x() - r.truth.x(), 2) + std::pow(r.estimate.y() - r.truth.y(), 2);
  Score s;
  s.estimates = estimates.size();
  if (s.estimates) s.position_rmse_mm = std::sqrt(se / static_cast<double>(s.estimates));
  return s;
}

void to_json(nlohmann::json& j, const Score& s) {
  j = {{"estimates", count(s.estimates)}};
  if (s.position_rmse_mm) j["position_rmse_mm"] = *s.position_rmse_mm;
}

// Fig. 3.1: each unknown unit's pose error from the whole window.
struct NetworkResult {
  Values position_error_mm, orientation_error_rad;  // by unit
  std::size_t unresolved = 0;
  Score score;
};

void to_json(nlohmann::json& j, const NetworkResult& r) {
  j = r.score;
  j["position_error_mm"] = printed(r.position_error_mm);
  j["orientation_error_rad"] = printed(r.orientation_error_rad);
  j["unresolved"] = count(r.unresolved);
}

// The moving swarm, scored every 5 s. The RMSE alone rewards an estimator that reports few
// units: how many of the unknown units had an estimate at the scoring times, the median error,
// and the share within 1 % of the range to the nearest unit (the thesis's accuracy band, §5.1).
struct SwarmResult {
  Score score;
  double estimated_fraction = 0;
  std::optional<double> median_error_mm, within_1pct_fraction;  // none without estimates
  runtime::RuntimeStats units;  // where the units' time went, summed
};

void to_json(nlohmann::json& j, const SwarmResult& r) {
  const auto& u = r.units;
  j = r.score;
  j.update({{"estimated_fraction", r.estimated_fraction},
            {"searches", count(u.searches)},
            {"hinted_searches", count(u.hinted_searches)},
            {"hint_first_stop_hits", count(u.hint_first_stop_hits)},
            {"visits_completed", count(u.targets_completed)},
            {"visits_timed_out", count(u.targets_timed_out)},
            {"detections", count(u.detections)},
            {"encoder_samples", count(u.encoder_samples)},
            {"lidar_readings", count(u.lidar_readings)},
            {"lidar_invalid", count(u.lidar_invalid)},
            {"lidar_not_scheduled", count(u.lidar_not_scheduled)},
            {"measurements_dropped", count(u.measurements_dropped)}});
  if (r.median_error_mm) j["median_error_mm"] = *r.median_error_mm;
  if (r.within_1pct_fraction) j["within_1pct_fraction"] = *r.within_1pct_fraction;
}

// report.json "time_sync": how well the units told swarm time, against the simulator's truth.
nlohmann::json sync_json(const sim::DeploymentSpec& d, const RunSummary& total) {
  std::vector<double> abs_ms;
  for (double e : total.sync_errors_s) abs_ms.push_back(std::abs(e) * 1e3);
  std::sort(abs_ms.begin(), abs_ms.end());
  auto q = [&](double p) {
    return abs_ms.empty()
               ? 0.0
               : abs_ms[std::min(abs_ms.size() - 1,
                                 static_cast<std::size_t>(p * static_cast<double>(abs_ms.size())))];
  };
  return {{"deployment",
           {{"clock_offset_s", printed(d.clock_offset_s, "{}")},
            {"clock_drift_ppm", printed(d.clock_drift_ppm, "{}")},
            {"latency_ms", printed(d.latency_ms, "{}")},
            {"jitter_ms", printed(d.jitter_ms, "{}")},
            {"loss", printed(d.loss, "{}")}}},
          {"error_median_ms", printed(q(0.5), "{:.4f}")},
          {"error_p95_ms", printed(q(0.95), "{:.4f}")},
          {"error_max_ms", printed(abs_ms.empty() ? 0.0 : abs_ms.back(), "{:.4f}")},
          {"samples", abs_ms.size()},
          {"measurements_unsynced", total.measurements_unsynced},
          {"retransmitted", total.retransmitted}};
}

// What every run reports besides its experiment's own metrics.
struct RunTotals {
  const RunSummary& total;
  bool faults_configured = false;  // the faults list is written even when none was injected
  std::string plugin;
  sim::DeploymentSpec deployment;
};

void to_json(nlohmann::json& j, const RunTotals& r) {
  const auto& t = r.total;
  j = {{"measurements", count(t.measurements)},
       {"frames", count(t.frames)},
       {"simulated_s", t.simulated_s},
       {"duplicates", count(t.duplicates)},
       {"missing", count(t.missing)},
       {"plugin", r.plugin},
       {"time_sync", sync_json(r.deployment, t)}};
  if (r.faults_configured) {  // each fault, when the unit recovered, what it cost
    j["faults"] = nlohmann::json::parse(faults_json(t.faults));
    j["faults_injected"] = count(
        std::count_if(t.faults.begin(), t.faults.end(), [](const auto& f) { return f.injected; }));
    j["faults_recovered"] = count(std::count_if(
        t.faults.begin(), t.faults.end(), [](const auto& f) { return f.recovered_s.has_value(); }));
  }
}

// What every runner needs of the run.
struct Run {
  const sim::Scenario& sc;
  const RunOptions& o;
  std::uint64_t seed;
  int threads;

  [[nodiscard]] int step() const { return std::max(1, o.subsample); }
  // Every step-th trial (smoke runs keep fewer).
  [[nodiscard]] std::vector<std::size_t> trial_indices() const {
    std::vector<std::size_t> idx;
    const std::size_t n = std::max<std::size_t>(1, sc.trials.size());
    for (std::size_t i = 0; i < n; i += static_cast<std::size_t>(step())) idx.push_back(i);
    return idx;
  }
  [[nodiscard]] std::string trial_name(std::size_t i) const {
    return sc.trials.empty() ? "trial-1" : sc.trials[i].name;
  }
};

// ---- §5.1 stationary grid ---------------------------------------------------------------------

using Readings = std::map<std::string, std::vector<Measurement>>;  // by unit

// The estimates at one landmark position: one per measurement of each unit (eq. 4.18/4.35)
// and, with several units, the i-th measurements of all of them together (eq. 4.41).
void estimate_position(Harness& harness, const sim::World& world,
                       const std::vector<UnitPlan>& plans, Readings& got,
                       const std::string& landmark, Eigen::Vector2d pos,
                       const std::string& trial_name, const std::string& group, Part& part) {
  double mean_range = 0;
  for (const auto& u : plans)
    mean_range += geometry::distance(world.unit_pose(u.id)->position(), pos) / plans.size();
  for (const auto& u : plans) {
    const double range = geometry::distance(world.unit_pose(u.id)->position(), pos);
    for (const auto& m : got[u.id]) {
      const std::vector<Measurement> one{m};
      auto problem = harness.base().problem_of(one);
      auto sol = harness.base().solve(one);
      if (!sol) continue;
      if (auto g = landmark_estimate(problem, *sol, landmark))
        part.estimates.push_back(
            estimate_record(trial_name, group, u.id, landmark, m.header.t, pos, *g, range));
    }
  }
  std::size_t n = SIZE_MAX;
  for (const auto& u : plans) n = std::min(n, got[u.id].size());
  for (std::size_t i = 0; i < n && plans.size() > 1; ++i) {
    std::vector<Measurement> ms;
    for (const auto& u : plans) ms.push_back(got[u.id][i]);
    auto problem = harness.base().problem_of(ms);
    auto sol = harness.base().solve(ms);
    if (!sol) continue;
    if (auto g = landmark_estimate(problem, *sol, landmark))
      part.estimates.push_back(estimate_record(trial_name, group, "collaborative", landmark,
                                               ms[0].header.t, pos, *g, mean_range));
  }
}

// Moves the landmark to `pos` and runs until every unit has its k readings of it.
hal::Status measure_at(Harness& harness, sim::World& world, const std::vector<UnitPlan>& plans,
                       Readings& got, const std::string& landmark, Eigen::Vector2d pos, int k) {
  if (auto s = world.place_landmark(landmark, pos); !s) return s;
  got.clear();
  // The landmark moved: the base's window holds the previous position's readings, which
  // the estimates below do not use; without this its once-a-second solve goes over every
  // reading of the trial so far (quadratic in the grid size).
  harness.base().clear_window();
  // The operator moved the landmark: every unit takes a fresh set of K (§5.1.1).
  for (const auto& u : plans) {
    harness.set_paused(u.id, false);
    harness.runtime(u.id).restart_cycle(0);
  }
  SWARMLOC_TRY(harness.run_until(
      [&] {
        return std::all_of(plans.begin(), plans.end(), [&](const UnitPlan& u) {
          return static_cast<int>(got[u.id].size()) >= k;
        });
      },
      30s));
  return {};
}

Part stationary_trial(const Run& run, std::size_t trial, std::atomic<int>& done_positions,
                      int total_positions) {
  const auto& [sc, o, seed, threads] = run;
  Part part;
  auto w = sc.build_world(trial);
  if (!w) return part.error = w.error(), part;
  sim::World& world = *w;
  const auto& e = sc.experiment;
  const std::string trial_name = run.trial_name(trial);
  int k = e.measurements_per_position;
  if (o.max_measurements > 0) k = std::min(k, o.max_measurements);
  std::vector<UnitPlan> plans;
  for (const auto& u : world.units()) plans.push_back({u.id, {e.landmark}, k, true});
  auto h = Harness::create(world, plans, harness_options(sc, o, seed + 101 * trial));
  if (!h) return part.error = h.error(), part;
  Harness& harness = **h;
  if (auto s = harness.start(); !s) return part.error = s.error(), part;
  add_markers(world, trial_name, part);

  Readings got;
  for (const auto& u : plans)
    harness.runtime(u.id).set_measurement_listener(
        [&got, &part, &world, &trial_name, &harness, k](const Measurement& m) {
          auto& mine = got[m.header.unit];
          if (static_cast<int>(mine.size()) >= k) return;
          mine.push_back(m);
          part.measurements.push_back(record_of(world, trial_name, m));
          // K readings taken: this unit waits until the landmark is moved (§5.1.1).
          if (static_cast<int>(mine.size()) >= k) harness.set_paused(m.header.unit, true);
        });
  for (int iy = 0; iy < e.ny; iy += run.step()) {
    for (int ix = 0; ix < e.nx; ix += run.step()) {
      const Eigen::Vector2d pos{e.x0 + ix * e.dx, e.y0 + iy * e.dy};
      if (auto s = measure_at(harness, world, plans, got, e.landmark, pos, k); !s)
        return part.error = s.error(), part;
      const std::string group = fmt::format("x{:02d}y{:02d}", ix, iy);
      estimate_position(harness, world, plans, got, e.landmark, pos, trial_name, group, part);
      const int d = ++done_positions;
      if (o.progress)
        o.progress(static_cast<double>(d) / total_positions,
                   fmt::format("{} {}", trial_name, group));
    }
  }
  part.summary = summarize(harness, world);
  return part;
}

hal::Result<StationaryResult> run_stationary(const Run& run, sim::Report& report,
                                             RunSummary& total) {
  const auto& e = run.sc.experiment;
  const int step = run.step();
  const auto idx = run.trial_indices();
  const int per_trial = ((e.nx + step - 1) / step) * ((e.ny + step - 1) / step);
  std::atomic<int> done{0};
  auto parts = run_parts<Part>(idx.size(), run.threads, [&](std::size_t i) {
    return stationary_trial(run, idx[i], done, per_trial * static_cast<int>(idx.size()));
  });
  if (auto err = first_error(parts)) return *err;
  merge(report, parts, total);
  const auto rmse = sim::group_rmse(report.estimates());
  StationaryResult r;
  for (const auto& u : run.sc.units)
    if (auto m = sim::median_rmse_pct(rmse, u.id, e.max_range_mm)) r.individual_rmse_pct[u.id] = *m;
  r.collaborative_rmse_pct = sim::median_rmse_pct(rmse, "collaborative", e.max_range_mm);
  for (std::size_t i : idx) {
    const std::string name = run.trial_name(i);
    std::vector<sim::GroupRmse> sub;
    for (const auto& g : rmse)
      if (g.trial == name) sub.push_back(g);
    if (auto m = sim::median_rmse_pct(sub, "collaborative", e.max_range_mm))
      r.collaborative_rmse_pct_by_trial[name] = *m;
  }
  return r;
}

// ---- §5.3 inter-calibration -------------------------------------------------------------------

struct InterCalibrationTrial : Part {
  // The first estimate from all the trial's measurements against the truth.
  std::optional<double> position_error_mm, orientation_error_rad;
};

// Estimates the unknown unit's pose from each consecutive block of n measurement pairs.
std::vector<geometry::Pose2> block_estimates(Harness& harness, Readings& got,
                                             const sim::Experiment& e, int n, std::size_t n_pairs,
                                             geometry::Pose2 truth, double dist,
                                             const std::string& trial_name,
                                             InterCalibrationTrial& part) {
  std::vector<geometry::Pose2> poses;
  for (std::size_t c = 0; (c + 1) * static_cast<std::size_t>(n) <= n_pairs; ++c) {
    std::vector<Measurement> ms;
    for (std::size_t i = c * n; i < (c + 1) * n; ++i) {
      ms.push_back(got[e.known][i]);
      ms.push_back(got[e.unknown][i]);
    }
    auto problem = harness.base().problem_of(ms);
    auto sol = harness.base().solve(ms);
    if (!sol) continue;
    auto u = unit_estimate(problem, *sol, e.unknown);
    if (!u || u->resolution != estimation::Resolution::full_pose) continue;
    poses.push_back({u->pose.mean.x_mm, u->pose.mean.y_mm, u->pose.mean.phi_rad});
    auto rec = estimate_record(trial_name, fmt::format("N={}", n),
                               std::string(harness.base().estimator_name()), e.unknown,
                               ms.back().header.t, truth.position(), u->pose.position(), dist);
    rec.truth_phi = truth.phi_rad;
    rec.estimate_phi = u->pose.mean.phi_rad;
    part.estimates.push_back(rec);
  }
  return poses;
}

InterCalibrationTrial intercal_trial(const Run& run, std::size_t trial,
                                     std::atomic<int>& done_trials, int total) {
  const auto& [sc, o, seed, threads] = run;
  InterCalibrationTrial part;
  auto w = sc.build_world(trial);
  if (!w) return part.error = w.error(), part;
  sim::World& world = *w;
  const auto& e = sc.experiment;
  const std::string trial_name = run.trial_name(trial);
  int k = e.measurement_counts.empty()
              ? 100
              : *std::max_element(e.measurement_counts.begin(), e.measurement_counts.end());
  if (o.max_measurements > 0) k = std::min(k, o.max_measurements);
  std::vector<UnitPlan> plans{{e.known, {e.unknown}, k, true}, {e.unknown, {e.known}, k, true}};
  auto h = Harness::create(world, plans, harness_options(sc, o, seed + 37 * trial));
  if (!h) return part.error = h.error(), part;
  Harness& harness = **h;
  if (auto s = harness.start(); !s) return part.error = s.error(), part;
  add_markers(world, trial_name, part);
  Readings got;
  for (const auto& u : plans)
    harness.runtime(u.id).set_measurement_listener([&](const Measurement& m) {
      if (static_cast<int>(got[m.header.unit].size()) < k) {
        got[m.header.unit].push_back(m);
        part.measurements.push_back(record_of(world, trial_name, m));
      }
    });
  auto r = harness.run_until(
      [&] { return static_cast<int>(std::min(got[e.known].size(), got[e.unknown].size())) >= k; },
      600s);
  if (!r) return part.error = r.error(), part;
  const auto truth = *world.unit_pose(e.unknown);
  const double dist = geometry::distance(truth.position(), world.unit_pose(e.known)->position());
  const std::size_t n_pairs = std::min(got[e.known].size(), got[e.unknown].size());
  std::vector<int> counts =
      e.measurement_counts.empty() ? std::vector<int>{k} : e.measurement_counts;
  for (int n : counts) {
    n = std::min(n, static_cast<int>(n_pairs));
    if (n <= 0) continue;
    const auto poses = block_estimates(harness, got, e, n, n_pairs, truth, dist, trial_name, part);
    part.rows.push_back(
        sim::inter_calibration_row(fmt::format("{} N={}", trial_name, n), poses, truth, dist));
    if (n == std::min(k, static_cast<int>(n_pairs)) && !poses.empty()) {
      part.position_error_mm = geometry::distance(poses.front().position(), truth.position());
      part.orientation_error_rad =
          std::abs(geometry::wrap_angle(poses.front().phi_rad - truth.phi_rad));
    }
  }
  part.summary = summarize(harness, world);
  const int d = ++done_trials;
  if (o.progress) o.progress(static_cast<double>(d) / total, trial_name);
  return part;
}

hal::Result<InterCalibrationResult> run_inter_calibration(const Run& run, sim::Report& report,
                                                          RunSummary& total) {
  const auto idx = run.trial_indices();
  std::atomic<int> done{0};
  auto parts = run_parts<InterCalibrationTrial>(idx.size(), run.threads, [&](std::size_t i) {
    return intercal_trial(run, idx[i], done, static_cast<int>(idx.size()));
  });
  if (auto err = first_error(parts)) return *err;
  InterCalibrationResult r;
  for (std::size_t i = 0; i < idx.size(); ++i) {
    const std::string name = run.trial_name(idx[i]);
    if (parts[i].position_error_mm) r.position_error_mm[name] = *parts[i].position_error_mm;
    if (parts[i].orientation_error_rad)
      r.orientation_error_rad[name] = *parts[i].orientation_error_rad;
  }
  merge(report, parts, total);
  return r;
}

// ---- §5.2 tracking ----------------------------------------------------------------------------

struct TrackingSpeed : Part {
  double tracked_fraction = 0;      // of the 1 s bins, by any unit
  Values tracked_fraction_by_unit;  // by unit
  Values max_tracked_range_mm;      // by unit
};

// Which 1 s bins had a tracked estimate, by unit and by any, and the largest range tracked at.
struct TrackedBins {
  std::map<std::string, std::vector<char>> by_unit;
  std::vector<char> any;
  Values max_range;

  TrackedBins(const std::vector<UnitPlan>& plans, std::size_t bins) : any(bins, 0) {
    for (const auto& u : plans) by_unit[u.id].assign(bins, 0);
  }
  // Tracked: the estimate is within 3 % of range (≥ 10 cm) of the robot's landmark.
  void add(const std::string& unit, std::size_t bin, double err, double range) {
    if (bin >= any.size() || err > std::max(100.0, 0.03 * range)) return;
    by_unit[unit][bin] = 1;
    any[bin] = 1;
    max_range[unit] = std::max(max_range[unit], range);
  }
  static double fraction(const std::vector<char>& v) {
    return v.empty() ? 0.0 : static_cast<double>(std::count(v.begin(), v.end(), 1)) / v.size();
  }
};

TrackingSpeed tracking_speed(const Run& run, double speed, std::atomic<int>& done, int total) {
  const auto& [sc, o, seed, threads] = run;
  TrackingSpeed part;
  auto w = sc.build_world(0, speed);
  if (!w) return part.error = w.error(), part;
  sim::World& world = *w;
  const auto& e = sc.experiment;
  const std::string trial_name = fmt::format("speed-{:.0f}", speed);
  const sim::LandmarkSpec* lm = nullptr;
  for (const auto& l : world.landmarks())
    if (l.id == e.landmark) lm = &l;
  if (!lm || !lm->carrier) {
    part.error = hal::make_error(
        ErrorKind::invalid_argument,
        fmt::format("{}: tracking needs landmark '{}' on a robot", sc.name, e.landmark));
    return part;
  }
  const sim::Carrier carrier = *lm->carrier;
  double duration = carrier.start_s + carrier.path.duration_s();
  if (o.subsample > 1) duration /= o.subsample;
  std::vector<UnitPlan> plans;
  for (const auto& u : world.units()) plans.push_back({u.id, {e.landmark}, 1 << 30, true});
  auto h = Harness::create(world, plans,
                           harness_options(sc, o, seed + static_cast<std::uint64_t>(speed)));
  if (!h) return part.error = h.error(), part;
  Harness& harness = **h;
  if (auto s = harness.start(); !s) return part.error = s.error(), part;
  add_markers(world, trial_name, part);
  const double t0 = std::chrono::duration<double>(world.clock().now().time_since_epoch()).count() -
                    world.time_s();
  auto truth_at = [&](double t_abs) {
    return carrier.path.pose_at(t_abs - t0 - carrier.start_s).to_world(carrier.mount_mm);
  };
  TrackedBins tracked(plans, static_cast<std::size_t>(std::ceil(duration)));
  for (const auto& u : plans)
    harness.runtime(u.id).set_measurement_listener([&](const Measurement& m) {
      part.measurements.push_back(record_of(world, trial_name, m));
      const std::vector<Measurement> one{m};
      auto problem = harness.base().problem_of(one);
      auto sol = harness.base().solve(one);
      if (!sol) return;
      auto g = landmark_estimate(problem, *sol, e.landmark);
      if (!g) return;
      const Eigen::Vector2d truth = truth_at(m.header.t);
      const double range = geometry::distance(world.unit_pose(m.header.unit)->position(), truth);
      const double t_rel = m.header.t - t0;
      const auto bin = static_cast<std::size_t>(std::max(0.0, t_rel));
      part.estimates.push_back(estimate_record(trial_name, fmt::format("t{:04d}", bin),
                                               m.header.unit, e.landmark, t_rel, truth, *g, range));
      tracked.add(m.header.unit, bin, std::hypot(g->mean.x() - truth.x(), g->mean.y() - truth.y()),
                  range);
    });
  double last_progress = 0;
  auto r = harness.run_until(
      [&] {
        const double t = world.time_s();
        if (o.progress && t - last_progress > 5) {
          last_progress = t;
          o.progress((done + t / duration) / total,
                     fmt::format("{} t={:.0f}/{:.0f} s", trial_name, t, duration));
        }
        return t >= duration;
      },
      secs(duration + 1));
  if (!r) return part.error = r.error(), part;
  std::vector<Eigen::Vector2d> path;
  for (double t = 0; t <= duration; t += 0.5)
    path.push_back(carrier.path.pose_at(t - carrier.start_s).to_world(carrier.mount_mm));
  part.paths[trial_name] = std::move(path);
  part.tracked_fraction = TrackedBins::fraction(tracked.any);
  for (const auto& u : plans) {
    part.tracked_fraction_by_unit[u.id] = TrackedBins::fraction(tracked.by_unit[u.id]);
    part.max_tracked_range_mm[u.id] = tracked.max_range[u.id];
  }
  part.summary = summarize(harness, world);
  ++done;
  return part;
}

hal::Result<TrackingResult> run_tracking(const Run& run, sim::Report& report, RunSummary& total) {
  const auto& e = run.sc.experiment;
  const std::vector<double> speeds =
      e.speeds_mm_s.empty() ? std::vector<double>{100.0} : e.speeds_mm_s;
  std::atomic<int> done{0};
  auto parts = run_parts<TrackingSpeed>(speeds.size(), run.threads, [&](std::size_t i) {
    return tracking_speed(run, speeds[i], done, static_cast<int>(speeds.size()));
  });
  if (auto err = first_error(parts)) return *err;
  TrackingResult r;
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    const std::string key = fmt::format("{:.0f}", speeds[i]);
    r.tracked_fraction[key] = parts[i].tracked_fraction;
    for (const auto& [unit, v] : parts[i].tracked_fraction_by_unit)
      r.tracked_fraction_by_unit[key + "." + unit] = v;
    for (const auto& [unit, v] : parts[i].max_tracked_range_mm)
      r.max_tracked_range_mm[key + "." + unit] = v;
  }
  merge(report, parts, total);
  return r;
}

// ---- Fig. 3.1 network and the swarm -----------------------------------------------------------

struct NetworkRun : Part {
  Values position_error_mm, orientation_error_rad;  // a static network's, by unit
  std::size_t unresolved = 0;  // a static network's unknown units without an estimate
  std::size_t unknown_units = 0;
  runtime::RuntimeStats units;  // a swarm's, summed over its units
};

// Who measures whom: the network's neighbours within the working range (the operator's
// plan). A swarm unit can detect every other unit (it has their colours) and the base
// assigns it targets from its estimates as they move; its initial plan is its nearest ones
// at deployment, the order its candidates are listed in.
std::vector<UnitPlan> network_plans(const sim::World& world, const sim::Experiment& e, bool swarm,
                                    int k) {
  std::vector<UnitPlan> plans;
  for (const auto& u : world.units()) {
    std::vector<std::pair<double, std::string>> near;
    const auto p = world.unit_pose(u.id)->position();
    for (const auto& v : world.units()) {
      if (v.id == u.id) continue;
      const double d = geometry::distance(p, world.unit_pose(v.id)->position());
      if (swarm || d <= e.max_range_mm) near.push_back({d, v.id});
    }
    std::sort(near.begin(), near.end());
    UnitPlan plan{u.id, {}, k, true};
    for (const auto& [d, id] : near) plan.targets.push_back(id);
    if (!plan.targets.empty()) plans.push_back(std::move(plan));
  }
  return plans;
}

// Scores the base's estimate now: every unknown unit's against its truth at time t (and tells
// the log, so a replay scores at the same instants against the same truth).
void record_solution(Harness& harness, const sim::World& world, const std::string& trial_name,
                     bool swarm, double t, Part& part, record::LogWriter* log) {
  const record::Truth truth = truth_of(world);
  if (log) (void)log->truth("score", world.now(), truth);
  auto sol = harness.base().solve_now();
  if (!sol) return;
  std::vector<std::string> unknown;
  for (const auto& spec : world.units())
    if (!spec.known) unknown.push_back(spec.id);
  auto records = score_solution(harness.base().last_problem(), *sol, truth.units, unknown,
                                trial_name, swarm, t, std::string(harness.base().estimator_name()));
  for (auto& r : records) part.estimates.push_back(std::move(r));
}

// A swarm runs for `duration`, the base's estimate scored every 5 s against the truth then.
hal::Result<bool> run_swarm_scored(Harness& harness, const sim::World& world, const RunOptions& o,
                                   double duration, Part& part, record::LogWriter* log) {
  double last_solve = 0;
  return harness.run_until(
      [&] {
        const double t = world.time_s();
        if (t - last_solve >= 5.0) {
          last_solve = t;
          record_solution(harness, world, "swarm", true, t, part, log);
          if (o.progress)
            o.progress(t / duration, fmt::format("swarm t={:.0f}/{:.0f} s", t, duration));
        }
        return t >= duration;
      },
      secs(duration));
}

// A static network runs until every unit visited each of its targets `visits` times.
hal::Result<bool> run_network_visits(Harness& harness, const sim::World& world, const RunOptions& o,
                                     const std::vector<UnitPlan>& plans, int visits,
                                     double duration) {
  std::size_t total_visits = 0;
  for (const auto& p : plans) total_visits += p.targets.size() * static_cast<std::size_t>(visits);
  double last_progress = 0;
  return harness.run_until(
      [&] {
        const double t = world.time_s();
        std::size_t visited = 0;
        for (const auto& p : plans) {
          const auto& st = harness.runtime(p.id).stats();
          visited += std::min<std::size_t>(st.targets_completed + st.targets_timed_out,
                                           p.targets.size() * visits);
        }
        if (o.progress && t - last_progress >= 5.0) {
          last_progress = t;
          o.progress(static_cast<double>(visited) / std::max<std::size_t>(1, total_visits),
                     fmt::format("network t={:.0f} s", t));
        }
        return visited >= total_visits;
      },
      secs(duration));
}

// A static network is scored once, on the whole window.
void score_network(Harness& harness, const sim::World& world, NetworkRun& part,
                   record::LogWriter* log) {
  record_solution(harness, world, "network", false, world.time_s(), part, log);
  for (const auto& rec : part.estimates) {
    part.position_error_mm[rec.target] =
        std::hypot(rec.estimate.x() - rec.truth.x(), rec.estimate.y() - rec.truth.y());
    if (rec.estimate_phi)
      part.orientation_error_rad[rec.target] =
          std::abs(geometry::wrap_angle(*rec.estimate_phi - *rec.truth_phi));
  }
  for (const auto& spec : world.units())
    if (!spec.known &&
        !unit_estimate(harness.base().last_problem(), *harness.base().last_solution(), spec.id))
      ++part.unresolved;
}

NetworkRun network_run(const Run& run) {
  const auto& [sc, o, seed, threads] = run;
  NetworkRun part;
  auto w = sc.build_world(0);
  if (!w) return part.error = w.error(), part;
  sim::World& world = *w;
  const auto& e = sc.experiment;
  const bool swarm = e.kind == sim::ExperimentKind::swarm;
  const std::string trial_name = swarm ? "swarm" : "network";
  const int k = o.max_measurements > 0 ? std::min(10, o.max_measurements) : 10;
  const auto plans = network_plans(world, e, swarm, k);
  auto ho = harness_options(sc, o, seed);
  // One run: its threads paint the frames and weigh the particles (the trial-parallel
  // experiments spend theirs on trials instead).
  ho.threads = threads;
  ho.on_step = o.on_step;  // one base station's loop: the live view may watch it
  // Moving units: the base forgets measurements older than the window (where a unit was).
  if (swarm && !(o.window_s > 0)) ho.window_s = kSwarmWindowS;
  if (swarm) {
    ho.assignment.enabled = true;
    ho.assignment.max_range_mm = e.max_range_mm;
    ho.target_timeout_s = kSwarmTargetTimeoutS;
  }
  if (!o.record.empty()) {
    auto log = record::LogWriter::create(o.record);
    if (!log) return part.error = log.error(), part;
    ho.record = std::move(log).value();
    ho.record_header = {
        {"scenario", sc.name}, {"experiment", swarm ? "swarm" : "network"}, {"seed", seed}};
  }
  record::LogWriter* log = ho.record.get();
  auto h = Harness::create(world, plans, ho);
  if (!h) return part.error = h.error(), part;
  Harness& harness = **h;
  if (auto s = harness.start(); !s) return part.error = s.error(), part;
  add_markers(world, trial_name, part);
  part.unknown_units = static_cast<std::size_t>(std::count_if(
      world.units().begin(), world.units().end(), [](const auto& u) { return !u.known; }));
  for (const auto& u : plans)
    harness.runtime(u.id).set_measurement_listener([&](const Measurement& m) {
      part.measurements.push_back(record_of(world, trial_name, m));
      if (log) (void)log->truth("truth", world.now(), truth_of(world));
    });
  double duration = swarm ? (e.duration_s > 0 ? e.duration_s : 120.0) : 900.0;
  if (o.subsample > 1 && swarm) duration /= o.subsample;
  auto r = swarm
               ? run_swarm_scored(harness, world, o, duration, part, log)
               : run_network_visits(harness, world, o, plans, std::max(1, e.rounds / 10), duration);
  if (!r) return part.error = r.error(), part;
  if (!swarm) score_network(harness, world, part, log);
  if (log) {
    (void)log->write({{"type", "end"}, {"t_ns", record::to_ns(world.clock().now())}});
    if (auto err = log->last_error()) return part.error = *err, part;
  }
  part.summary = summarize(harness, world);
  if (swarm)
    part.units = harness.runtime_totals();  // where the units' time went (the end-of-run log line)
  return part;
}

hal::Result<NetworkResult> run_network(const Run& run, sim::Report& report, RunSummary& total) {
  std::vector<NetworkRun> parts;
  parts.push_back(network_run(run));
  if (auto err = first_error(parts)) return *err;
  NetworkResult r;
  r.position_error_mm = parts[0].position_error_mm;
  r.orientation_error_rad = parts[0].orientation_error_rad;
  r.unresolved = parts[0].unresolved;
  merge(report, parts, total);
  r.score = score(report.estimates());
  return r;
}

hal::Result<SwarmResult> run_swarm(const Run& run, sim::Report& report, RunSummary& total) {
  std::vector<NetworkRun> parts;
  parts.push_back(network_run(run));
  if (auto err = first_error(parts)) return *err;
  SwarmResult r;
  r.units = parts[0].units;
  const std::size_t unknown = parts[0].unknown_units;
  merge(report, parts, total);
  const SwarmScore s = swarm_score(report.estimates(), unknown);
  r.score = {s.position_rmse_mm, s.estimates};
  r.estimated_fraction = s.estimated_fraction;
  r.median_error_mm = s.median_error_mm;
  r.within_1pct_fraction = s.within_1pct_fraction;
  return r;
}

}  // namespace

sim::EstimatorChoice resolve_estimator(const sim::Scenario& sc, const RunOptions& o) {
  sim::EstimatorChoice c = sc.estimator.value_or(sim::EstimatorChoice{"gaussian", "{}"});
  if (!o.plugin.empty() && o.plugin != c.plugin) c = {o.plugin, "{}"};
  if (!o.plugin_params.empty()) c.params_json = o.plugin_params;
  return c;
}

namespace {

// The run's options with the estimator resolved, once it is known to load.
hal::Result<RunOptions> with_estimator(const sim::Scenario& sc, const RunOptions& options) {
  RunOptions o = options;
  const auto chosen = resolve_estimator(sc, options);
  o.plugin = chosen.plugin;
  o.plugin_params = chosen.params_json;
  // Only the scenario's choice can fail to load here without the user having typed it: say
  // where it came from.
  const bool from_file = sc.estimator && options.plugin.empty() && options.plugin_params.empty();
  if (auto est = plugin_host::Estimator::open(o.plugin, o.plugin_params); !est) {
    if (!from_file) return std::move(est).error();
    return std::move(est).error().with_context(sc.file.string() + ": estimator");
  }
  return o;
}

// The experiment's own metrics into the report, or its error.
template <class R>
hal::Status report_metrics(hal::Result<R> r, sim::Report& report) {
  SWARMLOC_TRY_ASSIGN(const R metrics, std::move(r));
  report.set_metrics(nlohmann::json(metrics));
  return {};
}

hal::Status run_experiment(const Run& run, sim::Report& report, RunSummary& total) {
  switch (run.sc.experiment.kind) {
    case sim::ExperimentKind::stationary_grid:
      return report_metrics(run_stationary(run, report, total), report);
    case sim::ExperimentKind::inter_calibration:
      return report_metrics(run_inter_calibration(run, report, total), report);
    case sim::ExperimentKind::tracking:
      return report_metrics(run_tracking(run, report, total), report);
    case sim::ExperimentKind::network:
      return report_metrics(run_network(run, report, total), report);
    case sim::ExperimentKind::swarm:
      return report_metrics(run_swarm(run, report, total), report);
  }
  return hal::make_error(ErrorKind::invalid_argument, "unknown experiment kind");
}

}  // namespace

hal::Result<RunSummary> run_scenario(const sim::Scenario& sc, const RunOptions& options,
                                     sim::Report& report) {
  SWARMLOC_TRY_ASSIGN(const RunOptions o, with_estimator(sc, options));
  const int threads = o.threads > 0
                          ? o.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const Run run{sc, o, o.seed.value_or(sc.seed), threads};
  RunSummary total;
  SWARMLOC_TRY(run_experiment(run, report, total));
  const RunTotals totals{total, !sc.faults.empty() || !o.faults.empty(), o.plugin,
                         o.deployment ? *o.deployment : sc.deployment};
  report.set_metrics(nlohmann::json(totals));
  return total;
}

}  // namespace swarmloc::harness
