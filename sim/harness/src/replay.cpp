#include "swarmloc/harness/replay.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <optional>
#include <thread>

#include "swarmloc/geometry/angle.hpp"
#include "swarmloc/hal/clock.hpp"
#include "swarmloc/plugin_host/plugin.hpp"
#include "swarmloc/record/log.hpp"

namespace swarmloc::harness {

namespace {

using hal::ErrorKind;
using nlohmann::json;

// The network as the log saw it: measurements are queued by the replay and handed to the base's
// handler in poll(), as every transport does; what the base publishes goes nowhere.
class ReplayTransport : public transport::Transport {
 public:
  hal::Status publish(const transport::Message&) override {
    ++published_;
    return {};
  }
  hal::Status subscribe(transport::MessageKind kind, const std::string&,
                        transport::Handler handler) override {
    if (kind == transport::MessageKind::measurement) handler_ = std::move(handler);
    return {};
  }
  std::size_t poll(std::chrono::milliseconds) override {
    std::size_t n = 0;
    for (; !inbox_.empty(); ++n) {
      const transport::Message m = std::move(inbox_.front());
      inbox_.pop_front();
      if (handler_) handler_(m);
    }
    return n;
  }
  [[nodiscard]] bool connected() const override { return true; }
  [[nodiscard]] transport::TransportStats stats() const override {
    transport::TransportStats s;
    s.published = published_;
    return s;
  }
  void push(transport::Message m) { inbox_.push_back(std::move(m)); }

 private:
  transport::Handler handler_;
  std::deque<transport::Message> inbox_;
  std::uint64_t published_ = 0;
};

// The log's estimator unless the options choose another (as `sim --plugin` over a scenario's).
plugin_host::EstimatorSelection chosen_estimator(const base::BaseConfig& cfg,
                                                 const ReplayOptions& o) {
  plugin_host::EstimatorSelection sel = cfg.estimator;
  if (!o.plugin.empty() && o.plugin != sel.plugin) sel = {o.plugin, "{}"};
  if (!o.params_json.empty()) sel.params_json = o.params_json;
  return sel;
}

// The truth of a measurement: the simulator writes a truth record as each unit takes one, so the
// record nearest the measurement's stamp is that instant.
class RecentTruth {
 public:
  void add(std::int64_t t_ns, record::Truth t) {
    items_.emplace_back(t_ns, std::move(t));
    while (items_.size() > 1 && items_.back().first - items_.front().first > kKeepNs)
      items_.pop_front();
  }
  [[nodiscard]] const record::Truth* nearest(std::int64_t t_ns) const {
    const record::Truth* best = nullptr;
    std::int64_t d = kKeepNs;
    for (const auto& [t, truth] : items_)
      if (std::llabs(t - t_ns) <= d) {
        d = std::llabs(t - t_ns);
        best = &truth;
      }
    return best;
  }

 private:
  static constexpr std::int64_t kKeepNs = 2'000'000'000;  // longer than any network delay
  std::deque<std::pair<std::int64_t, record::Truth>> items_;
};

sim::MeasurementRecord measurement_record(const std::string& trial, double t,
                                          const transport::Measurement& m,
                                          const record::Truth* truth) {
  sim::MeasurementRecord r;
  r.trial = trial;
  r.from = m.header.unit;
  r.to = m.target;
  r.t = t;
  r.rho = m.rho;
  r.theta = m.theta;
  r.sigma_rho = m.sigma_rho;
  r.sigma_theta = m.sigma_theta;
  if (!truth) return r;
  const auto p = truth->units.find(m.header.unit);
  std::optional<Eigen::Vector2d> q;
  if (auto u = truth->units.find(m.target); u != truth->units.end()) q = u->second.position();
  if (auto l = truth->landmarks.find(m.target); l != truth->landmarks.end()) q = l->second;
  if (p != truth->units.end() && q) {
    r.true_rho = geometry::distance(p->second.position(), *q);
    r.true_theta =
        geometry::wrap_angle(geometry::bearing(p->second.position(), *q) - p->second.phi_rad);
  }
  return r;
}

class Replayer {
 public:
  Replayer(record::LogReader reader, base::BaseConfig cfg, plugin_host::Estimator est,
           ReplayResult& out, std::function<void(double, double)> progress,
           const ReplayOptions& options)
      : reader_(std::move(reader)),
        out_(out),
        progress_(std::move(progress)),
        realtime_(options.realtime),
        on_step_(options.on_step) {
    const json& h = reader_.header();
    t0_ns_ = h.value("t0_ns", std::int64_t{0});
    out_.scenario = h.value("scenario", "");
    out_.experiment = h.value("experiment", "");
    swarm_ = out_.experiment == "swarm";
    trial_ = swarm_ ? "swarm" : "network";
    for (const auto& u : cfg.units)
      if (!u.pose) unknown_.push_back(u.id);
    out_.unknown_units = unknown_.size();
    known_ = cfg.units;
    smoothing_ = est.has_smoothed();
    out_.has_smoothed = smoothing_;
    clock_.advance_to(record::from_ns(t0_ns_));
    base_ = std::make_unique<base::BaseStation>(std::move(cfg), std::move(est), transport_, clock_,
                                                log::null_sink(), transport::counted_epochs());
  }

  hal::Status run() {
    SWARMLOC_TRY(base_->start());
    next_due_ = step();  // as the simulator's harness does before any unit runs
    std::int64_t last_ns = t0_ns_;
    while (true) {
      SWARMLOC_TRY_ASSIGN(auto rec, reader_.next());
      if (!rec) break;
      ++out_.records;
      last_ns = std::max(last_ns, rec->t_ns);
      if (rec->type == "rx") {
        on_rx(*rec);
      } else if (rec->type == "truth") {
        if (!markers_done_) add_markers(*rec->truth);
        truths_.add(rec->t_ns, std::move(*rec->truth));
      } else if (rec->type == "score") {
        SWARMLOC_TRY(on_score(*rec));
      } else if (rec->type == "end") {
        flush();
        advance(record::from_ns(rec->t_ns), true);
      }
      if (progress_ && rec->t_ns - last_progress_ns_ >= 5'000'000'000) {
        last_progress_ns_ = rec->t_ns;
        progress_(reader_.fraction_read(), static_cast<double>(rec->t_ns - t0_ns_) * 1e-9);
      }
    }
    flush();
    score_smoothed();
    out_.truncated = reader_.truncated();
    out_.duration_s = static_cast<double>(last_ns - t0_ns_) * 1e-9;
    out_.stats = base_->stats();
    return {};
  }

 private:
  // The base's steps that fall due before `t` (and at `t` when inclusive).
  void advance(hal::TimePoint t, bool inclusive) {
    while (next_due_ < t || (inclusive && next_due_ == t)) {
      move_to(next_due_);
      next_due_ = step();
    }
  }
  // One step of the base's loop, timing the estimator run it may make.
  hal::TimePoint step() {
    const auto solves = base_->stats().solves, failures = base_->stats().solve_failures;
    const auto w0 = std::chrono::steady_clock::now();
    const auto next = base_->step();
    if (base_->stats().solves != solves || base_->stats().solve_failures != failures)
      out_.solve_s.push_back(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count());
    if (base_->stats().solves != solves) ask_smoothed();
    if (on_step_)
      on_step_(*base_, std::chrono::duration<double>(clock_.now().time_since_epoch()).count(),
               truths_.nearest(record::to_ns(clock_.now())));
    return next;
  }
  // The base's clock to `t`, after the wall clock got there first when paced.
  void move_to(hal::TimePoint t) {
    if (realtime_) {
      if (!paced_from_) paced_from_ = std::pair{std::chrono::steady_clock::now(), clock_.now()};
      std::this_thread::sleep_until(paced_from_->first + (t - paced_from_->second));
    }
    clock_.advance_to(t);
  }
  // Measurements one poll of the base took in are handed over together; its step at that
  // instant polls them, then does what falls due then (as in the step that read them).
  void flush() {
    if (!pending_) return;
    move_to(*pending_);
    next_due_ = step();
    pending_.reset();
  }
  void on_rx(const record::LogRecord& rec) {
    const auto t = record::from_ns(rec.t_ns);
    // One group per poll of the base (two polls may share an instant); a log without poll
    // numbers groups by instant.
    if (pending_ && (*pending_ != t || rec.poll != pending_poll_)) flush();
    if (!pending_) {
      advance(t, false);
      pending_ = t;
      pending_poll_ = rec.poll;
    }
    const auto& m = std::get<transport::Measurement>(*rec.message);
    ++out_.received;
    // With the simulator's truth, measurements.csv has each reading against it.
    if (const auto* truth = truths_.nearest(static_cast<std::int64_t>(m.header.t * 1e9)))
      out_.report.add(
          measurement_record(trial_, static_cast<double>(rec.t_ns - t0_ns_) * 1e-9, m, truth));
    transport_.push(*rec.message);
  }
  // The simulator scored here, before its base's step at this instant.
  hal::Status on_score(const record::LogRecord& rec) {
    flush();
    const auto t = record::from_ns(rec.t_ns);
    advance(t, false);
    move_to(t);
    if (!markers_done_) add_markers(*rec.truth);
    const auto w0 = std::chrono::steady_clock::now();
    auto sol = base_->solve_now();
    out_.solve_s.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count());
    ++out_.scored_instants;
    const double ts = static_cast<double>(rec.t_ns - t0_ns_) * 1e-9;
    if (smoothing_ && swarm_)
      instants_.push_back({ts, static_cast<double>(rec.t_ns) * 1e-9, rec.truth->units, {}, true});
    if (!sol) return {};
    for (auto& r : score_solution(base_->last_problem(), *sol, rec.truth->units, unknown_, trial_,
                                  swarm_, ts, std::string(base_->estimator_name())))
      out_.report.add(std::move(r));
    ask_smoothed();
    return {};
  }
  // After a solve: every scoring instant still open is asked for again. Each unit's newest
  // answer stands; an instant closes when the estimator no longer resolves any unit there (it
  // left the window) or kSmoothedMaxLagS after it.
  void ask_smoothed() {
    if (!smoothing_) return;
    const double now = std::chrono::duration<double>(clock_.now().time_since_epoch()).count();
    for (auto& in : instants_) {
      if (!in.open) continue;
      if (now - in.t_clock > kSmoothedMaxLagS) {
        in.open = false;
        continue;
      }
      auto sol = base_->estimator().smoothed(base_->last_problem(), in.t_clock);
      if (!sol) continue;
      const auto& units = base_->last_problem().units;
      // The known units are echoed: only the others tell whether the instant is still held.
      bool any = false;
      for (std::size_t i = 0; i < units.size(); ++i)
        any = any ||
              (!units[i].pose && sol->units[i].resolution != estimation::Resolution::unresolved);
      if (!any) {
        if (!in.best.empty()) in.open = false;
        continue;
      }
      // While the instant is still in the window, a unit the estimator stops resolving there
      // was withdrawn (found lost and placed again): its earlier answer goes too.
      for (std::size_t i = 0; i < units.size(); ++i) {
        if (units[i].pose) continue;
        if (sol->units[i].resolution == estimation::Resolution::unresolved)
          in.best.erase(units[i].id);
        else
          in.best[units[i].id] = sol->units[i];
      }
    }
  }
  // The smoothed answers, scored as the causal ones are.
  void score_smoothed() {
    const estimation::Problem& p = base_->last_problem();
    for (const auto& in : instants_) {
      estimation::Solution sol;
      sol.units.resize(p.units.size());
      for (std::size_t i = 0; i < p.units.size(); ++i)
        if (auto it = in.best.find(p.units[i].id); it != in.best.end()) sol.units[i] = it->second;
      for (auto& r : score_solution(p, sol, in.truth, unknown_, trial_, swarm_, in.t,
                                    std::string(base_->estimator_name())))
        out_.smoothed.push_back(std::move(r));
    }
  }
  void add_markers(const record::Truth& truth) {
    markers_done_ = true;
    for (const auto& u : known_)
      if (auto it = truth.units.find(u.id); it != truth.units.end())
        out_.report.add(sim::UnitMarker{trial_, u.id, it->second, u.pose.has_value()});
  }

  record::LogReader reader_;
  ReplayResult& out_;
  std::function<void(double, double)> progress_;  // (share of the file read, log seconds)
  hal::ManualClock clock_{hal::TimePoint{}};
  ReplayTransport transport_;
  std::unique_ptr<base::BaseStation> base_;
  std::int64_t t0_ns_ = 0, last_progress_ns_ = 0;
  bool swarm_ = false, markers_done_ = false;
  std::string trial_;
  std::vector<std::string> unknown_;
  std::vector<base::BaseUnit> known_;  // every unit of the config, in its order
  RecentTruth truths_;
  struct Instant {
    double t, t_clock;  // world seconds (the scores' t) and the base's clock seconds
    std::map<std::string, geometry::Pose2> truth;
    std::map<std::string, estimation::UnitEstimate> best;  // each unit's newest smoothed answer
    bool open;
  };
  bool smoothing_ = false;
  std::vector<Instant> instants_;
  hal::TimePoint next_due_{};
  std::optional<hal::TimePoint> pending_;
  std::optional<std::uint64_t> pending_poll_;
  bool realtime_ = false;
  std::optional<std::pair<std::chrono::steady_clock::time_point, hal::TimePoint>> paced_from_;
  std::function<void(const base::BaseStation&, double now_s, const record::Truth*)> on_step_;
};

}  // namespace

hal::Result<ReplayResult> replay_log(const std::filesystem::path& log,
                                     const ReplayOptions& options) {
  const auto wall0 = std::chrono::steady_clock::now();
  SWARMLOC_TRY_ASSIGN(auto reader, record::LogReader::open(log));
  const json& h = reader.header();
  if (!h.contains("base") || !h["base"].is_object())
    return hal::make_error(ErrorKind::protocol,
                           fmt::format("{}:1: header: no 'base' config", log.string()));
  SWARMLOC_TRY_ASSIGN(auto cfg,
                      base::parse_base_config(h["base"].dump(), log.string() + ": header 'base'"));
  const auto sel = chosen_estimator(cfg, options);
  SWARMLOC_TRY_ASSIGN(auto est, plugin_host::Estimator::open(sel.plugin, sel.params_json));
  cfg.estimator = sel;
  ReplayResult out;
  out.report = sim::Report(h.value("scenario", std::string("replay")));
  out.plugin = sel.plugin;
  out.params_json = sel.params_json;
  std::function<void(double, double)> progress;
  if (options.progress)
    progress = [&options](double f, double t) {
      options.progress(f, fmt::format("replay t={:.0f} s", t));
    };
  Replayer r(std::move(reader), std::move(cfg), std::move(est), out, std::move(progress), options);
  SWARMLOC_TRY(r.run());
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  out.report.set_metrics(replay_metrics(out));
  return out;
}

nlohmann::json replay_metrics(const ReplayResult& r) {
  json j = json::object();
  if (r.experiment == "swarm") {
    const SwarmScore s = swarm_score(r.report.estimates(), r.unknown_units);
    j["estimates"] = s.estimates;
    if (s.position_rmse_mm) j["position_rmse_mm"] = *s.position_rmse_mm;
    j["estimated_fraction"] = s.estimated_fraction;
    if (s.median_error_mm) j["median_error_mm"] = *s.median_error_mm;
    if (s.within_1pct_fraction) j["within_1pct_fraction"] = *s.within_1pct_fraction;
  } else if (r.experiment == "network") {
    json pos = json::object(), phi = json::object();
    double se = 0;
    for (const auto& e : r.report.estimates()) {
      const double d = std::hypot(e.estimate.x() - e.truth.x(), e.estimate.y() - e.truth.y());
      pos[e.target] = d;
      se += d * d;
      if (e.estimate_phi)
        phi[e.target] = std::abs(geometry::wrap_angle(*e.estimate_phi - *e.truth_phi));
    }
    const auto n = r.report.estimates().size();
    j["estimates"] = n;
    if (n) j["position_rmse_mm"] = std::sqrt(se / static_cast<double>(n));
    j["position_error_mm"] = pos;
    j["orientation_error_rad"] = phi;
    j["unresolved"] = r.unknown_units - std::min(r.unknown_units, n);
  }
  if (r.experiment == "swarm" && r.has_smoothed) {
    // As the causal score above: a value without estimates is left out, not null.
    json sm = error_stats_json(error_stats(r.smoothed, r.unknown_units));
    for (auto it = sm.begin(); it != sm.end();) it = it->is_null() ? sm.erase(it) : std::next(it);
    j["smoothed"] = sm;
  }
  std::vector<double> solve = r.solve_s;
  std::sort(solve.begin(), solve.end());
  double sum = 0;
  for (double s : solve) sum += s;
  const auto& b = r.stats;
  j["replay"] = {
      {"plugin", r.plugin},
      {"params", json::parse(r.params_json, nullptr, false)},
      {"records", r.records},
      {"received", r.received},
      {"accepted", b.accepted},
      {"dropped", b.duplicates + b.stale + b.implausible + b.future + b.too_old + b.unknown_unit +
                      b.unknown_target},
      {"solves", solve.size()},
      {"solve_failures", b.solve_failures},
      {"solve_ms_mean", solve.empty() ? 0.0 : 1e3 * sum / static_cast<double>(solve.size())},
      {"solve_ms_p95",
       solve.empty()
           ? 0.0
           : 1e3 *
                 solve[std::min(solve.size() - 1, static_cast<std::size_t>(0.95 * solve.size()))]},
      {"log_s", r.duration_s},
      {"wall_s", r.wall_s},
      {"truncated", r.truncated}};
  return j;
}

}  // namespace swarmloc::harness
