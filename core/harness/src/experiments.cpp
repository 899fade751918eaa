// Scenario runners: the thesis experiments through the full simulated stack.
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <mutex>
#include <numeric>
#include <set>
#include <thread>

#include "swarmloc/harness/harness.hpp"

namespace swarmloc::harness {

namespace {

using hal::ErrorKind;
using namespace std::chrono_literals;
using transport::Measurement;

hal::Duration secs(double s) { return std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double>(s)); }

// Everything one independent part of a run (a trial, a speed) produces; merged in order.
struct Part {
  std::vector<sim::EstimateRecord> estimates;
  std::vector<sim::MeasurementRecord> measurements;
  std::vector<sim::UnitMarker> markers;
  std::vector<sim::InterCalibrationRow> rows;
  std::map<std::string, std::vector<Eigen::Vector2d>> paths;
  std::map<std::string, double> numbers;  // per-part metrics, merged by key
  RunSummary summary;
  std::optional<hal::Error> error;
};

// Runs fn(i) for i in [0, n) on up to `threads` threads; parts come back in index order.
std::vector<Part> run_parts(std::size_t n, int threads, const std::function<Part(std::size_t)>& fn) {
  std::vector<Part> parts(n);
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

HarnessOptions harness_options(const sim::Scenario& sc, const RunOptions& o, std::uint64_t seed) {
  HarnessOptions h;
  h.plugin = o.plugin;
  h.plugin_params = o.plugin_params;
  h.seed = seed;
  h.realtime = o.realtime;
  h.camera_latency_calibrated = o.camera_latency_calibrated;
  h.log = o.log;
  if (o.window_s > 0) h.window_s = o.window_s;
  h.deployment = o.deployment ? *o.deployment : sc.deployment;
  h.faults = sc.faults;  // the scenario's, then the run's (swarmloc sim --faults)
  h.faults.insert(h.faults.end(), o.faults.begin(), o.faults.end());
  return h;
}

sim::MeasurementRecord record_of(const sim::World& world, const std::string& trial, const Measurement& m) {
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
std::optional<geometry::Gaussian2> landmark_estimate(const estimation::Problem& p, const estimation::Solution& s,
                                                     const std::string& id) {
  for (std::size_t i = 0; i < p.landmarks.size(); ++i)
    if (p.landmarks[i].id == id && s.landmarks[i].resolution != estimation::Resolution::unresolved)
      return s.landmarks[i].position;
  for (std::size_t i = 0; i < p.units.size(); ++i)
    if (p.units[i].id == id && s.units[i].resolution != estimation::Resolution::unresolved)
      return s.units[i].pose.position();
  return std::nullopt;
}

std::optional<estimation::UnitEstimate> unit_estimate(const estimation::Problem& p, const estimation::Solution& s,
                                                      const std::string& id) {
  for (std::size_t i = 0; i < p.units.size(); ++i)
    if (p.units[i].id == id && s.units[i].resolution != estimation::Resolution::unresolved) return s.units[i];
  return std::nullopt;
}

sim::EstimateRecord estimate_record(std::string trial, std::string group, std::string estimator, std::string target,
                                    double t, Eigen::Vector2d truth, const geometry::Gaussian2& g, double range) {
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
  for (const auto& u : world.units()) part.markers.push_back({trial, u.id, *world.unit_pose(u.id), u.known});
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

// report.json "time_sync": how well the units told swarm time, against the simulator's truth.
std::string sync_json(const sim::DeploymentSpec& d, const RunSummary& total) {
  std::vector<double> abs_ms;
  for (double e : total.sync_errors_s) abs_ms.push_back(std::abs(e) * 1e3);
  std::sort(abs_ms.begin(), abs_ms.end());
  auto q = [&](double p) {
    return abs_ms.empty() ? 0.0 : abs_ms[std::min(abs_ms.size() - 1, static_cast<std::size_t>(p * static_cast<double>(abs_ms.size())))];
  };
  return fmt::format(
      "{{\"deployment\": {{\"clock_offset_s\": {}, \"clock_drift_ppm\": {}, \"latency_ms\": {}, \"jitter_ms\": {}, \"loss\": {}}}, "
      "\"error_median_ms\": {:.4f}, \"error_p95_ms\": {:.4f}, \"error_max_ms\": {:.4f}, \"samples\": {}, "
      "\"measurements_unsynced\": {}, \"retransmitted\": {}}}",
      d.clock_offset_s, d.clock_drift_ppm, d.latency_ms, d.jitter_ms, d.loss, q(0.5), q(0.95),
      abs_ms.empty() ? 0.0 : abs_ms.back(), abs_ms.size(), total.measurements_unsynced, total.retransmitted);
}

std::string json_map(const std::map<std::string, double>& m) {
  std::string s = "{";
  for (const auto& [k, v] : m) s += fmt::format("{}\"{}\": {:.6g}", s.size() > 1 ? ", " : "", k, v);
  return s + "}";
}

// ---- §5.1 stationary grid ---------------------------------------------------------------------

Part stationary_trial(const sim::Scenario& sc, std::size_t trial, const RunOptions& o, std::uint64_t seed,
                      std::atomic<int>& done_positions, int total_positions) {
  Part part;
  auto w = sc.build_world(trial);
  if (!w) return part.error = w.error(), part;
  sim::World& world = *w;
  const auto& e = sc.experiment;
  const std::string trial_name = sc.trials.empty() ? "trial-1" : sc.trials[trial].name;
  int k = e.measurements_per_position;
  if (o.max_measurements > 0) k = std::min(k, o.max_measurements);
  std::vector<UnitPlan> plans;
  for (const auto& u : world.units()) plans.push_back({u.id, {e.landmark}, k, true});
  auto h = Harness::create(world, plans, harness_options(sc, o, seed + 101 * trial));
  if (!h) return part.error = h.error(), part;
  Harness& harness = **h;
  if (auto s = harness.start(); !s) return part.error = s.error(), part;
  add_markers(world, trial_name, part);

  std::map<std::string, std::vector<Measurement>> got;
  for (const auto& u : plans)
    harness.runtime(u.id).set_measurement_listener([&got, &part, &world, &trial_name, &harness, k](const Measurement& m) {
      auto& mine = got[m.header.unit];
      if (static_cast<int>(mine.size()) >= k) return;
      mine.push_back(m);
      part.measurements.push_back(record_of(world, trial_name, m));
      // K readings taken: this unit waits until the landmark is moved (§5.1.1).
      if (static_cast<int>(mine.size()) >= k) harness.set_paused(m.header.unit, true);
    });
  const int step = std::max(1, o.subsample);
  for (int iy = 0; iy < e.ny; iy += step) {
    for (int ix = 0; ix < e.nx; ix += step) {
      const Eigen::Vector2d pos{e.x0 + ix * e.dx, e.y0 + iy * e.dy};
      if (auto s = world.place_landmark(e.landmark, pos); !s) return part.error = s.error(), part;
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
      auto r = harness.run_until(
          [&] {
            return std::all_of(plans.begin(), plans.end(), [&](const UnitPlan& u) {
              return static_cast<int>(got[u.id].size()) >= k;
            });
          },
          30s);
      if (!r) return part.error = r.error(), part;
      const std::string group = fmt::format("x{:02d}y{:02d}", ix, iy);
      double mean_range = 0;
      for (const auto& u : plans) mean_range += geometry::distance(world.unit_pose(u.id)->position(), pos) / plans.size();
      // Individual estimates (eq. 4.18/4.35): one per measurement of one unit.
      for (const auto& u : plans) {
        const double range = geometry::distance(world.unit_pose(u.id)->position(), pos);
        for (const auto& m : got[u.id]) {
          const std::vector<Measurement> one{m};
          auto problem = harness.base().problem_of(one);
          auto sol = harness.base().solve(one);
          if (!sol) continue;
          if (auto g = landmark_estimate(problem, *sol, e.landmark))
            part.estimates.push_back(estimate_record(trial_name, group, u.id, e.landmark, m.header.t, pos, *g, range));
        }
      }
      // Collaborative (eq. 4.41): the k-th measurement of every unit together.
      std::size_t n = SIZE_MAX;
      for (const auto& u : plans) n = std::min(n, got[u.id].size());
      for (std::size_t i = 0; i < n && plans.size() > 1; ++i) {
        std::vector<Measurement> ms;
        for (const auto& u : plans) ms.push_back(got[u.id][i]);
        auto problem = harness.base().problem_of(ms);
        auto sol = harness.base().solve(ms);
        if (!sol) continue;
        if (auto g = landmark_estimate(problem, *sol, e.landmark))
          part.estimates.push_back(estimate_record(trial_name, group, "collaborative", e.landmark, ms[0].header.t, pos, *g, mean_range));
      }
      const int d = ++done_positions;
      if (o.progress) o.progress(static_cast<double>(d) / total_positions, fmt::format("{} {}", trial_name, group));
    }
  }
  part.summary = summarize(harness, world);
  return part;
}

// ---- §5.3 inter-calibration -------------------------------------------------------------------

Part intercal_trial(const sim::Scenario& sc, std::size_t trial, const RunOptions& o, std::uint64_t seed,
                    std::atomic<int>& done_trials, int total) {
  Part part;
  auto w = sc.build_world(trial);
  if (!w) return part.error = w.error(), part;
  sim::World& world = *w;
  const auto& e = sc.experiment;
  const std::string trial_name = sc.trials.empty() ? "trial-1" : sc.trials[trial].name;
  int k = e.measurement_counts.empty() ? 100 : *std::max_element(e.measurement_counts.begin(), e.measurement_counts.end());
  if (o.max_measurements > 0) k = std::min(k, o.max_measurements);
  std::vector<UnitPlan> plans{{e.known, {e.unknown}, k, true}, {e.unknown, {e.known}, k, true}};
  auto h = Harness::create(world, plans, harness_options(sc, o, seed + 37 * trial));
  if (!h) return part.error = h.error(), part;
  Harness& harness = **h;
  if (auto s = harness.start(); !s) return part.error = s.error(), part;
  add_markers(world, trial_name, part);
  std::map<std::string, std::vector<Measurement>> got;
  for (const auto& u : plans)
    harness.runtime(u.id).set_measurement_listener([&](const Measurement& m) {
      if (static_cast<int>(got[m.header.unit].size()) < k) {
        got[m.header.unit].push_back(m);
        part.measurements.push_back(record_of(world, trial_name, m));
      }
    });
  auto r = harness.run_until(
      [&] { return static_cast<int>(std::min(got[e.known].size(), got[e.unknown].size())) >= k; }, 600s);
  if (!r) return part.error = r.error(), part;
  const auto truth = *world.unit_pose(e.unknown);
  const double dist = geometry::distance(truth.position(), world.unit_pose(e.known)->position());
  const std::size_t n_pairs = std::min(got[e.known].size(), got[e.unknown].size());
  std::vector<int> counts = e.measurement_counts.empty() ? std::vector<int>{k} : e.measurement_counts;
  for (int n : counts) {
    n = std::min(n, static_cast<int>(n_pairs));
    if (n <= 0) continue;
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
      auto rec = estimate_record(trial_name, fmt::format("N={}", n), std::string(harness.base().estimator_name()),
                                 e.unknown, ms.back().header.t, truth.position(), u->pose.position(), dist);
      rec.truth_phi = truth.phi_rad;
      rec.estimate_phi = u->pose.mean.phi_rad;
      part.estimates.push_back(rec);
    }
    part.rows.push_back(sim::inter_calibration_row(fmt::format("{} N={}", trial_name, n), poses, truth, dist));
    if (n == std::min(k, static_cast<int>(n_pairs)) && !poses.empty()) {
      part.numbers["position_error_mm"] = geometry::distance(poses.front().position(), truth.position());
      part.numbers["orientation_error_rad"] = std::abs(geometry::wrap_angle(poses.front().phi_rad - truth.phi_rad));
    }
  }
  part.summary = summarize(harness, world);
  const int d = ++done_trials;
  if (o.progress) o.progress(static_cast<double>(d) / total, trial_name);
  return part;
}

// ---- §5.2 tracking ----------------------------------------------------------------------------

Part tracking_speed(const sim::Scenario& sc, double speed, const RunOptions& o, std::uint64_t seed,
                    std::atomic<int>& done, int total) {
  Part part;
  auto w = sc.build_world(0, speed);
  if (!w) return part.error = w.error(), part;
  sim::World& world = *w;
  const auto& e = sc.experiment;
  const std::string trial_name = fmt::format("speed-{:.0f}", speed);
  const sim::LandmarkSpec* lm = nullptr;
  for (const auto& l : world.landmarks())
    if (l.id == e.landmark) lm = &l;
  if (!lm || !lm->carrier) {
    part.error = hal::make_error(ErrorKind::invalid_argument, fmt::format("{}: tracking needs landmark '{}' on a robot", sc.name, e.landmark));
    return part;
  }
  const sim::Carrier carrier = *lm->carrier;
  double duration = carrier.start_s + carrier.path.duration_s();
  if (o.subsample > 1) duration /= o.subsample;
  std::vector<UnitPlan> plans;
  for (const auto& u : world.units()) plans.push_back({u.id, {e.landmark}, 1 << 30, true});
  auto h = Harness::create(world, plans, harness_options(sc, o, seed + static_cast<std::uint64_t>(speed)));
  if (!h) return part.error = h.error(), part;
  Harness& harness = **h;
  if (auto s = harness.start(); !s) return part.error = s.error(), part;
  add_markers(world, trial_name, part);
  const double t0 = std::chrono::duration<double>(world.clock().now().time_since_epoch()).count() - world.time_s();
  auto truth_at = [&](double t_abs) { return carrier.path.pose_at(t_abs - t0 - carrier.start_s).to_world(carrier.mount_mm); };
  const auto bins = static_cast<std::size_t>(std::ceil(duration));
  std::map<std::string, std::vector<char>> tracked;
  std::vector<char> any(bins, 0);
  std::map<std::string, double> max_range;
  for (const auto& u : plans) tracked[u.id].assign(bins, 0);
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
      part.estimates.push_back(estimate_record(trial_name, fmt::format("t{:04d}", bin), m.header.unit, e.landmark,
                                               t_rel, truth, *g, range));
      // Tracked: the estimate is within 3 % of range (≥ 10 cm) of the robot's landmark.
      const double err = std::hypot(g->mean.x() - truth.x(), g->mean.y() - truth.y());
      if (bin < bins && err <= std::max(100.0, 0.03 * range)) {
        tracked[m.header.unit][bin] = 1;
        any[bin] = 1;
        max_range[m.header.unit] = std::max(max_range[m.header.unit], range);
      }
    });
  double last_progress = 0;
  auto r = harness.run_until(
      [&] {
        const double t = world.time_s();
        if (o.progress && t - last_progress > 5) {
          last_progress = t;
          o.progress((done + t / duration) / total, fmt::format("{} t={:.0f}/{:.0f} s", trial_name, t, duration));
        }
        return t >= duration;
      },
      secs(duration + 1));
  if (!r) return part.error = r.error(), part;
  std::vector<Eigen::Vector2d> path;
  for (double t = 0; t <= duration; t += 0.5) path.push_back(carrier.path.pose_at(t - carrier.start_s).to_world(carrier.mount_mm));
  part.paths[trial_name] = std::move(path);
  const auto frac = [](const std::vector<char>& v) {
    return v.empty() ? 0.0 : static_cast<double>(std::count(v.begin(), v.end(), 1)) / v.size();
  };
  part.numbers["tracked_fraction"] = frac(any);
  for (const auto& u : plans) {
    part.numbers["tracked_fraction." + u.id] = frac(tracked[u.id]);
    part.numbers["max_tracked_range_mm." + u.id] = max_range[u.id];
  }
  part.summary = summarize(harness, world);
  ++done;
  return part;
}

// ---- Fig. 3.1 network and the swarm -----------------------------------------------------------

Part network_run(const sim::Scenario& sc, const RunOptions& o, std::uint64_t seed) {
  Part part;
  auto w = sc.build_world(0);
  if (!w) return part.error = w.error(), part;
  sim::World& world = *w;
  const auto& e = sc.experiment;
  const bool swarm = e.kind == sim::ExperimentKind::swarm;
  const std::string trial_name = swarm ? "swarm" : "network";
  const int k = o.max_measurements > 0 ? std::min(10, o.max_measurements) : 10;
  // Who measures whom: the network's neighbours within the working range (the operator's
  // plan). A swarm unit can detect every other unit (it has their colours) and the base
  // assigns it targets from its estimates as they move; its initial plan is its nearest ones
  // at deployment, the order its candidates are listed in.
  std::vector<UnitPlan> plans;
  for (const auto& u : world.units()) {
    std::vector<std::pair<double, std::string>> near;
    const auto p = world.unit_pose(u.id)->position();
    for (const auto& v : world.units())
      if (v.id != u.id) {
        const double d = geometry::distance(p, world.unit_pose(v.id)->position());
        if (d <= e.max_range_mm) near.push_back({d, v.id});
      }
    if (swarm) {
      near.clear();
      for (const auto& v : world.units())
        if (v.id != u.id) near.push_back({geometry::distance(p, world.unit_pose(v.id)->position()), v.id});
    }
    std::sort(near.begin(), near.end());
    UnitPlan plan{u.id, {}, k, true};
    for (const auto& [d, id] : near) plan.targets.push_back(id);
    if (!plan.targets.empty()) plans.push_back(std::move(plan));
  }
  auto ho = harness_options(sc, o, seed);
  // Moving units: the base forgets measurements older than the window (where a unit was).
  if (swarm && !(o.window_s > 0)) ho.window_s = kSwarmWindowS;
  if (swarm) {
    ho.assignment.enabled = true;
    ho.assignment.max_range_mm = e.max_range_mm;
    ho.target_timeout_s = kSwarmTargetTimeoutS;
  }
  auto h = Harness::create(world, plans, ho);
  if (!h) return part.error = h.error(), part;
  Harness& harness = **h;
  if (auto s = harness.start(); !s) return part.error = s.error(), part;
  add_markers(world, trial_name, part);
  part.numbers["unknown_units"] = static_cast<double>(
      std::count_if(world.units().begin(), world.units().end(), [](const auto& u) { return !u.known; }));
  for (const auto& u : plans)
    harness.runtime(u.id).set_measurement_listener(
        [&](const Measurement& m) { part.measurements.push_back(record_of(world, trial_name, m)); });
  const int visits = std::max(1, e.rounds / 10);
  double duration = swarm ? (e.duration_s > 0 ? e.duration_s : 120.0) : 900.0;
  if (o.subsample > 1 && swarm) duration /= o.subsample;
  std::size_t total_visits = 0;
  for (const auto& p : plans) total_visits += p.targets.size() * static_cast<std::size_t>(visits);
  double last_solve = 0;
  auto record_solution = [&](double t) {
    auto sol = harness.base().solve_now();
    if (!sol) return;
    const auto& problem = harness.base().last_problem();
    for (const auto& spec : world.units()) {
      if (spec.known) continue;
      auto u = unit_estimate(problem, *sol, spec.id);
      if (!u) continue;
      const auto truth = *world.unit_pose(spec.id);
      double nearest = 1e18;
      for (const auto& a : world.units())
        if (a.id != spec.id) nearest = std::min(nearest, geometry::distance(truth.position(), world.unit_pose(a.id)->position()));
      auto rec = estimate_record(trial_name, swarm ? fmt::format("t{:04.0f}", t) : spec.id, std::string(harness.base().estimator_name()),
                                 spec.id, t, truth.position(), u->pose.position(), nearest);
      if (u->resolution == estimation::Resolution::full_pose) {
        rec.truth_phi = truth.phi_rad;
        rec.estimate_phi = u->pose.mean.phi_rad;
      }
      part.estimates.push_back(rec);
    }
  };
  auto r = harness.run_until(
      [&] {
        const double t = world.time_s();
        if (swarm) {
          if (t - last_solve >= 5.0) {  // the base's estimate every 5 s, scored against the truth then
            last_solve = t;
            record_solution(t);
            if (o.progress) o.progress(t / duration, fmt::format("swarm t={:.0f}/{:.0f} s", t, duration));
          }
          return t >= duration;
        }
        std::size_t visited = 0;
        for (const auto& p : plans) {
          const auto& st = harness.runtime(p.id).stats();
          visited += std::min<std::size_t>(st.targets_completed + st.targets_timed_out, p.targets.size() * visits);
        }
        if (o.progress && t - last_solve >= 5.0) {
          last_solve = t;
          o.progress(static_cast<double>(visited) / std::max<std::size_t>(1, total_visits), fmt::format("network t={:.0f} s", t));
        }
        return visited >= total_visits;
      },
      secs(duration));
  if (!r) return part.error = r.error(), part;
  // A swarm was scored every 5 s above; a static network once, on the whole window.
  if (!swarm) {
    record_solution(world.time_s());
    for (const auto& rec : part.estimates) {
      part.numbers["position_error_mm." + rec.target] = std::hypot(rec.estimate.x() - rec.truth.x(), rec.estimate.y() - rec.truth.y());
      if (rec.estimate_phi) part.numbers["orientation_error_rad." + rec.target] = std::abs(geometry::wrap_angle(*rec.estimate_phi - *rec.truth_phi));
    }
    std::size_t unresolved = 0;
    for (const auto& spec : world.units())
      if (!spec.known && !unit_estimate(harness.base().last_problem(), *harness.base().last_solution(), spec.id)) ++unresolved;
    part.numbers["unresolved"] = static_cast<double>(unresolved);
  }
  part.summary = summarize(harness, world);
  if (swarm) {  // where the units' time went (the end-of-run log line)
    const auto t = harness.runtime_totals();
    part.numbers["searches"] = static_cast<double>(t.searches);
    part.numbers["hinted_searches"] = static_cast<double>(t.hinted_searches);
    part.numbers["hint_first_stop_hits"] = static_cast<double>(t.hint_first_stop_hits);
    part.numbers["visits_completed"] = static_cast<double>(t.targets_completed);
    part.numbers["visits_timed_out"] = static_cast<double>(t.targets_timed_out);
    part.numbers["detections"] = static_cast<double>(t.detections);
    part.numbers["encoder_samples"] = static_cast<double>(t.encoder_samples);
    part.numbers["lidar_readings"] = static_cast<double>(t.lidar_readings);
    part.numbers["lidar_invalid"] = static_cast<double>(t.lidar_invalid);
    part.numbers["lidar_not_scheduled"] = static_cast<double>(t.lidar_not_scheduled);
    part.numbers["measurements_dropped"] = static_cast<double>(t.measurements_dropped);
  }
  return part;
}

void merge(sim::Report& report, std::vector<Part>& parts, RunSummary& total) {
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
    total.sync_errors_s.insert(total.sync_errors_s.end(), p.summary.sync_errors_s.begin(), p.summary.sync_errors_s.end());
    total.measurements_unsynced += p.summary.measurements_unsynced;
    total.retransmitted += p.summary.retransmitted;
  }
}

std::optional<hal::Error> first_error(const std::vector<Part>& parts) {
  for (const auto& p : parts)
    if (p.error) return p.error;
  return std::nullopt;
}

}  // namespace

sim::EstimatorChoice resolve_estimator(const sim::Scenario& sc, const RunOptions& o) {
  sim::EstimatorChoice c = sc.estimator.value_or(sim::EstimatorChoice{"gaussian", "{}"});
  if (!o.plugin.empty() && o.plugin != c.plugin) c = {o.plugin, "{}"};
  if (!o.plugin_params.empty()) c.params_json = o.plugin_params;
  return c;
}

hal::Result<RunSummary> run_scenario(const sim::Scenario& sc, const RunOptions& options, sim::Report& report) {
  RunOptions o = options;
  const auto chosen = resolve_estimator(sc, options);
  o.plugin = chosen.plugin;
  o.plugin_params = chosen.params_json;
  // Only the scenario's choice can fail to load here without the user having typed it: say
  // where it came from.
  const bool from_file = sc.estimator && options.plugin.empty() && options.plugin_params.empty();
  if (auto est = estimator::Estimator::open(o.plugin, o.plugin_params); !est) {
    if (!from_file) return std::move(est).error();
    return hal::make_error(est.error().kind, fmt::format("{}: estimator: {}", sc.file.string(), est.error().message));
  }
  const std::uint64_t seed = o.seed.value_or(sc.seed);
  const int threads = o.threads > 0 ? o.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  RunSummary total;
  const auto& e = sc.experiment;
  const int step = std::max(1, o.subsample);
  auto trial_indices = [&] {
    std::vector<std::size_t> idx;
    const std::size_t n = std::max<std::size_t>(1, sc.trials.size());
    for (std::size_t i = 0; i < n; i += static_cast<std::size_t>(step)) idx.push_back(i);
    return idx;
  };
  switch (e.kind) {
    case sim::ExperimentKind::stationary_grid: {
      const auto idx = trial_indices();
      const int per_trial = ((e.nx + step - 1) / step) * ((e.ny + step - 1) / step);
      std::atomic<int> done{0};
      auto parts = run_parts(idx.size(), threads, [&](std::size_t i) {
        return stationary_trial(sc, idx[i], o, seed, done, per_trial * static_cast<int>(idx.size()));
      });
      if (auto err = first_error(parts)) return *err;
      merge(report, parts, total);
      const auto rmse = sim::group_rmse(report.estimates());
      std::map<std::string, double> individual;
      for (const auto& u : sc.units)
        if (auto m = sim::median_rmse_pct(rmse, u.id, e.max_range_mm)) individual[u.id] = *m;
      report.set_metric_json("individual_rmse_pct", json_map(individual));
      if (auto m = sim::median_rmse_pct(rmse, "collaborative", e.max_range_mm)) report.set_metric("collaborative_rmse_pct", *m);
      std::map<std::string, double> per_trial_collab;
      for (std::size_t i = 0; i < idx.size(); ++i) {
        const std::string name = sc.trials.empty() ? "trial-1" : sc.trials[idx[i]].name;
        std::vector<sim::GroupRmse> sub;
        for (const auto& g : rmse)
          if (g.trial == name) sub.push_back(g);
        if (auto m = sim::median_rmse_pct(sub, "collaborative", e.max_range_mm)) per_trial_collab[name] = *m;
      }
      report.set_metric_json("collaborative_rmse_pct_by_trial", json_map(per_trial_collab));
      break;
    }
    case sim::ExperimentKind::inter_calibration: {
      const auto idx = trial_indices();
      std::atomic<int> done{0};
      auto parts = run_parts(idx.size(), threads, [&](std::size_t i) {
        return intercal_trial(sc, idx[i], o, seed, done, static_cast<int>(idx.size()));
      });
      if (auto err = first_error(parts)) return *err;
      std::map<std::string, double> pos, ori;
      for (std::size_t i = 0; i < idx.size(); ++i) {
        const std::string name = sc.trials.empty() ? "trial-1" : sc.trials[idx[i]].name;
        if (parts[i].numbers.count("position_error_mm")) pos[name] = parts[i].numbers["position_error_mm"];
        if (parts[i].numbers.count("orientation_error_rad")) ori[name] = parts[i].numbers["orientation_error_rad"];
      }
      merge(report, parts, total);
      report.set_metric_json("position_error_mm", json_map(pos));
      report.set_metric_json("orientation_error_rad", json_map(ori));
      break;
    }
    case sim::ExperimentKind::tracking: {
      std::vector<double> speeds = e.speeds_mm_s.empty() ? std::vector<double>{100.0} : e.speeds_mm_s;
      std::atomic<int> done{0};
      auto parts = run_parts(speeds.size(), threads, [&](std::size_t i) {
        return tracking_speed(sc, speeds[i], o, seed, done, static_cast<int>(speeds.size()));
      });
      if (auto err = first_error(parts)) return *err;
      std::map<std::string, double> frac;
      std::map<std::string, double> by_unit, ranges;
      for (std::size_t i = 0; i < speeds.size(); ++i) {
        const std::string key = fmt::format("{:.0f}", speeds[i]);
        frac[key] = parts[i].numbers["tracked_fraction"];
        for (const auto& [k, v] : parts[i].numbers) {
          if (k.rfind("tracked_fraction.", 0) == 0) by_unit[key + "." + k.substr(17)] = v;
          if (k.rfind("max_tracked_range_mm.", 0) == 0) ranges[key + "." + k.substr(21)] = v;
        }
      }
      merge(report, parts, total);
      report.set_metric_json("tracked_fraction", json_map(frac));
      report.set_metric_json("tracked_fraction_by_unit", json_map(by_unit));
      report.set_metric_json("max_tracked_range_mm", json_map(ranges));
      break;
    }
    case sim::ExperimentKind::network:
    case sim::ExperimentKind::swarm: {
      std::vector<Part> parts;
      parts.push_back(network_run(sc, o, seed));
      if (auto err = first_error(parts)) return *err;
      std::map<std::string, double> pos, ori;
      for (const auto& [k, v] : parts[0].numbers) {
        if (k.rfind("position_error_mm.", 0) == 0) pos[k.substr(18)] = v;
        if (k.rfind("orientation_error_rad.", 0) == 0) ori[k.substr(22)] = v;
      }
      const double unresolved = parts[0].numbers["unresolved"];
      const auto unknown = static_cast<std::size_t>(parts[0].numbers["unknown_units"]);
      std::map<std::string, double> search;
      for (const char* key : {"searches", "hinted_searches", "hint_first_stop_hits", "visits_completed", "visits_timed_out",
                              "detections", "encoder_samples", "lidar_readings", "lidar_invalid", "lidar_not_scheduled", "measurements_dropped"})
        if (parts[0].numbers.count(key)) search[key] = parts[0].numbers[key];
      merge(report, parts, total);
      if (e.kind == sim::ExperimentKind::network) {
        report.set_metric_json("position_error_mm", json_map(pos));
        report.set_metric_json("orientation_error_rad", json_map(ori));
        report.set_metric("unresolved", unresolved);
      }
      double se = 0;
      std::size_t n = 0;
      for (const auto& r : report.estimates()) {
        se += std::pow(r.estimate.x() - r.truth.x(), 2) + std::pow(r.estimate.y() - r.truth.y(), 2);
        ++n;
      }
      if (n) report.set_metric("position_rmse_mm", std::sqrt(se / n));
      report.set_metric("estimates", static_cast<double>(n));
      if (e.kind == sim::ExperimentKind::swarm) {
        // The RMSE alone rewards an estimator that reports few units: how many of the unknown
        // units had an estimate at the scoring times, the median error, and the share within
        // 1 % of the range to the nearest unit (the thesis's accuracy band, §5.1).
        std::set<std::string> instants;
        std::vector<double> errors;
        std::size_t within = 0;
        for (const auto& r : report.estimates()) {
          instants.insert(r.group);
          errors.push_back(std::hypot(r.estimate.x() - r.truth.x(), r.estimate.y() - r.truth.y()));
          if (errors.back() <= 0.01 * r.range_mm) ++within;
        }
        const std::size_t scored = instants.size() * unknown;
        report.set_metric("estimated_fraction", scored ? static_cast<double>(n) / static_cast<double>(scored) : 0.0);
        for (const auto& [key, v] : search) report.set_metric(key, v);
        if (!errors.empty()) {
          std::nth_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(errors.size() / 2), errors.end());
          report.set_metric("median_error_mm", errors[errors.size() / 2]);
          report.set_metric("within_1pct_fraction", static_cast<double>(within) / static_cast<double>(errors.size()));
        }
      }
      break;
    }
  }
  report.set_metric("measurements", static_cast<double>(total.measurements));
  report.set_metric("frames", static_cast<double>(total.frames));
  report.set_metric("simulated_s", total.simulated_s);
  report.set_metric("duplicates", static_cast<double>(total.duplicates));
  report.set_metric("missing", static_cast<double>(total.missing));
  if (!sc.faults.empty() || !o.faults.empty()) {  // each fault, when the unit recovered, what it cost
    report.set_metric_json("faults", faults_json(total.faults));
    report.set_metric("faults_injected", static_cast<double>(std::count_if(
                                             total.faults.begin(), total.faults.end(), [](const auto& f) { return f.injected; })));
    report.set_metric("faults_recovered", static_cast<double>(std::count_if(
                                              total.faults.begin(), total.faults.end(), [](const auto& f) { return f.recovered_s.has_value(); })));
  }
  report.set_metric_json("plugin", fmt::format("\"{}\"", o.plugin));
  report.set_metric_json("time_sync", sync_json(o.deployment ? *o.deployment : sc.deployment, total));
  return total;
}

}  // namespace swarmloc::harness
