#include "swarmloc/base/base_station.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "swarmloc/transport/messages.hpp"

namespace swarmloc::base {

namespace {

using hal::ErrorKind;
using namespace std::chrono_literals;

// A measurement in flight across a slot boundary must not overlap the next group's first
// reading: the last part of every slot is a guard (one LIDAR-Lite acquisition is < 20 ms).
constexpr double kGuardFraction = 0.1;

hal::Duration secs(double s) {
  return std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double>(s));
}

}  // namespace

std::optional<transport::PointingHint> pointing_hint(const HintNode& unit, const HintNode& target,
                                                     double max_speed_mm_s) {
  if (!unit.has_heading) return std::nullopt;  // a bearing in its frame needs its heading
  const double dx = target.x_mm - unit.x_mm, dy = target.y_mm - unit.y_mm;
  const double d2 = dx * dx + dy * dy;
  if (!(d2 >= 1.0)) return std::nullopt;  // on top of each other: no direction
  const double bearing = std::remainder(std::atan2(dy, dx) - unit.phi_rad, 2 * std::numbers::pi);
  // First order: theta = atan2(yt - yu, xt - xu) - phi_u. Its gradient is (dy, -dx)/d² and
  // -1 in the unit's (x, y, phi), (-dy, dx)/d² in the target's (x, y): a position error
  // counts only across the line of sight, divided by the distance.
  const Eigen::RowVector3d ju(dy / d2, -dx / d2, -1.0);
  const Eigen::RowVector2d jt(-dy / d2, dx / d2);
  double var = (ju * unit.cov * ju.transpose())(0, 0) +
               (jt * target.cov.topLeftCorner<2, 2>() * jt.transpose())(0, 0);
  // An estimate made age_s ago: either end may have driven max_speed·age since, across the
  // line of sight at worst (the same allowance the assignment ages its estimates with).
  const double mu = max_speed_mm_s * std::max(0.0, unit.age_s),
               mt = max_speed_mm_s * std::max(0.0, target.age_s);
  var += (mu * mu + mt * mt) / d2;
  // No hint is sharper than one encoder step (2π/4096), and a receiver refuses σ = 0.
  const double sigma = std::max(std::sqrt(std::max(0.0, var)), 2 * std::numbers::pi / 4096.0);
  if (!(sigma <= kMaxHintSigmaRad)) return std::nullopt;  // no better than a blind search
  return transport::PointingHint{bearing < std::numbers::pi ? bearing : -std::numbers::pi, sigma};
}

std::vector<std::vector<std::string>> lidar_groups(const std::vector<BaseUnit>& units) {
  auto targets = [&](const BaseUnit& a, const std::string& b) {
    return a.targets.empty() || std::find(a.targets.begin(), a.targets.end(), b) != a.targets.end();
  };
  std::vector<std::vector<std::string>> groups;
  std::vector<int> colour(units.size(), -1);
  for (std::size_t i = 0; i < units.size(); ++i) {
    for (int c = 0;; ++c) {
      bool clash = false;
      for (std::size_t j = 0; j < i && !clash; ++j)
        clash = colour[j] == c && targets(units[i], units[j].id) && targets(units[j], units[i].id);
      if (!clash) {
        colour[i] = c;
        if (static_cast<std::size_t>(c) >= groups.size())
          groups.resize(static_cast<std::size_t>(c) + 1);
        groups[static_cast<std::size_t>(c)].push_back(units[i].id);
        break;
      }
    }
  }
  return groups;
}

BaseStation::BaseStation(BaseConfig config, plugin_host::Estimator estimator,
                         transport::Transport& transport, hal::Clock& clock, log::LogSink log,
                         transport::EpochSource epochs)
    : config_(std::move(config)),
      estimator_(std::move(estimator)),
      transport_(transport),
      clock_(clock),
      log_(log ? std::move(log) : log::null_sink()) {
  for (const auto& u : config_.units) unit_ids_.insert(u.id);
  known_targets_ = unit_ids_;
  known_targets_.insert(config_.landmarks.begin(), config_.landmarks.end());
  if (config_.assignment.enabled) {
    // Until the base has estimates, the plan is each unit's first candidates (its config
    // lists them in order of preference, e.g. nearest first at deployment).
    for (const auto& u : config_.units) {
      auto& first = assigned_[u.id];
      first.assign(
          u.targets.begin(),
          u.targets.begin() + static_cast<std::ptrdiff_t>(std::min(
                                  u.targets.size(),
                                  static_cast<std::size_t>(config_.assignment.targets_per_unit))));
    }
  } else {
    // Without assignment every unit may range any of its targets: whole units take turns.
    groups_ = lidar_groups(config_.units);
  }
  epoch_ = epochs();  // a restarted base is a new epoch: units re-sync (time_server.hpp)
  time_server_ = std::make_unique<timesync::TimeServer>(
      transport_, clock_, epoch_,
      [this](const std::string& id) { return unit_ids_.count(id) > 0; });
}

double BaseStation::seconds(hal::TimePoint t) const {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}

hal::Status BaseStation::start() {
  SWARMLOC_TRY(transport_.subscribe(transport::MessageKind::measurement, "",
                                    [this](const transport::Message& m) {
                                      on_measurement(std::get<transport::Measurement>(m));
                                    }));
  SWARMLOC_TRY(time_server_->start());
  const auto now = clock_.now();
  next_schedule_ = now;
  next_solve_ = now + secs(1.0 / config_.rate_hz);
  next_assignment_ = now + secs(config_.assignment.period_s);
  std::string lidar = !config_.schedule_enabled    ? "LiDAR unscheduled"
                      : config_.assignment.enabled ? "LiDAR turns per assigned facing pair"
                                                   : "LiDAR groups";
  if (config_.schedule_enabled && !config_.assignment.enabled)
    for (const auto& grp : groups_) lidar += fmt::format(" [{}]", fmt::join(grp, ","));
  log_(log::LogLevel::info, "base",
       fmt::format("started: {} units, estimator {}, {}", config_.units.size(), estimator_.name(),
                   lidar));
  return {};
}

void BaseStation::on_measurement(const transport::Measurement& m) {
  ++stats_.received;
  if (!unit_ids_.count(m.header.unit)) {
    ++stats_.unknown_unit;
    return;
  }
  // Before the sequence tracker: a message refused for its time must not move its stream.
  const double now = seconds(clock_.now());
  if (m.header.t > now + config_.max_future_s) {
    const auto n = ++stats_.future;
    if ((n & (n - 1)) == 0)
      log_(log::LogLevel::warn, "base",
           fmt::format("{}: dropped a measurement stamped {:.3f} s ahead of the base's swarm time "
                       "(max_future_s {}; {} so far): is the unit's time sync right?",
                       m.header.unit, m.header.t - now, config_.max_future_s, n));
    return;
  }
  const auto a = tracker_.observe(transport::MessageKind::measurement, m.header);
  if (a == transport::Arrival::duplicate) {
    ++stats_.duplicates;
    return;
  }
  if (a == transport::Arrival::stale_epoch) {
    ++stats_.stale;
    const auto st = tracker_.stats(m.header.unit, transport::MessageKind::measurement);
    if (st.interleaved > interleaved_seen_[m.header.unit]) {
      interleaved_seen_[m.header.unit] = st.interleaved;
      ++stats_.interleaved;
      // A restart leaves a straggler or two; from the 4th on (then the 8th, 16th, ...) it is
      // two live runs, and the older one's readings are all lost.
      const auto n = st.interleaved;
      if (n >= 4 && (n & (n - 1)) == 0)
        log_(log::LogLevel::warn, "base",
             fmt::format("{}: two runs of this unit send at once (epoch {} keeps arriving "
                         "between those of the newer epoch {}, {} times): two processes run as "
                         "unit {}? Only the newer run's measurements are used; stop one",
                         m.header.unit, m.header.epoch, st.epoch, n, m.header.unit));
    }
    return;
  }
  if (a == transport::Arrival::implausible) {
    ++stats_.implausible;
    const auto n = tracker_.stats(m.header.unit, transport::MessageKind::measurement).implausible;
    if ((n & (n - 1)) == 0)  // the 1st, 2nd, 4th, ...: a flood cannot flood the log
      log_(log::LogLevel::warn, "base",
           fmt::format("{}: dropped a measurement with an implausible sequence number {} or "
                       "epoch {} ({} so far; see docs/reliability.md)",
                       m.header.unit, m.header.seq, m.header.epoch, n));
    return;
  }
  if (m.header.t < now - config_.window_s) {  // it would leave the window at the next solve
    ++stats_.too_old;
    return;
  }
  if (!known_targets_.count(m.target) && !new_targets_.count(m.target) &&
      new_targets_.size() >= config_.max_new_landmarks) {
    const auto n = ++stats_.unknown_target;
    if ((n & (n - 1)) == 0)
      log_(log::LogLevel::warn, "base",
           fmt::format("{}: dropped a measurement of '{}', neither a unit nor a landmark of the "
                       "config, with {} such targets in the window already (max_new_landmarks; "
                       "{} dropped so far)",
                       m.header.unit, m.target, new_targets_.size(), n));
    return;
  }
  ++stats_.accepted;
  push_window(m);
  while (window_size_ > config_.max_measurements) evict_for_cap();
  if (listener_) listener_(m);
}

void BaseStation::push_window(const transport::Measurement& m) {
  if (!known_targets_.count(m.target)) ++new_targets_[m.target];
  const auto it = window_.try_emplace(m.header.unit).first;
  auto& q = it->second;
  if (!q.empty()) shares_.erase({q.size(), q.front().order, &it->first});
  q.push_back({next_order_++, m});
  shares_.insert({q.size(), q.front().order, &it->first});
  ++window_size_;
}

void BaseStation::pop_window(const std::string& unit, std::deque<Held>& q) {
  shares_.erase({q.size(), q.front().order, &unit});
  const auto it = new_targets_.find(q.front().m.target);
  if (it != new_targets_.end() && --it->second == 0) new_targets_.erase(it);
  q.pop_front();
  --window_size_;
  if (!q.empty()) shares_.insert({q.size(), q.front().order, &unit});
}

// The window holds max_measurements: the unit holding the most gives up its oldest. A unit
// within its share (max_measurements / the units sending) never loses a measurement to
// another's flood; the loss is counted per unit and logged (the 1st, 2nd, 4th, ... per unit).
void BaseStation::evict_for_cap() {
  const std::string& unit = *shares_.begin()->unit;
  auto& q = window_.at(unit);
  const std::size_t held = q.size();
  pop_window(unit, q);
  ++stats_.window_evicted;
  ++stats_.window_full;
  const auto n = ++stats_.window_full_by_unit[unit];
  if ((n & (n - 1)) == 0)
    log_(log::LogLevel::warn, "base",
         fmt::format("{}: the window is full (max_measurements {}): dropped this unit's oldest "
                     "measurement, it holds the most ({} of {}; {} dropped so far); the other "
                     "units keep theirs",
                     unit, config_.max_measurements, held, window_size_ + 1, n));
}

std::vector<transport::Measurement> BaseStation::window() const {
  std::vector<const Held*> all;
  all.reserve(window_size_);
  for (const auto& [unit, q] : window_)
    for (const auto& h : q) all.push_back(&h);
  std::sort(all.begin(), all.end(),
            [](const Held* a, const Held* b) { return a->order < b->order; });
  std::vector<transport::Measurement> ms;
  ms.reserve(all.size());
  for (const Held* h : all) ms.push_back(h->m);
  return ms;
}

std::vector<transport::Measurement> BaseStation::window_since(double t_s) const {
  std::vector<transport::Measurement> ms;
  // Each unit's queue is in arrival order: walk back from its newest arrival to the first
  // one stamped before t_s (a late arrival older than that ends the walk early).
  for (const auto& [unit, q] : window_)
    for (auto it = q.rbegin(); it != q.rend() && it->m.header.t >= t_s; ++it) ms.push_back(it->m);
  return ms;
}

std::size_t BaseStation::window_share(const std::string& unit) const {
  const auto it = window_.find(unit);
  return it == window_.end() ? 0 : it->second.size();
}

void BaseStation::clear_window() {
  window_.clear();
  shares_.clear();
  new_targets_.clear();
  window_size_ = 0;
}

estimation::Problem BaseStation::problem_of(const std::vector<transport::Measurement>& ms) const {
  estimation::Problem p;
  std::map<std::string, std::uint32_t> index;
  for (const auto& u : config_.units) {
    index[u.id] = static_cast<std::uint32_t>(p.units.size());
    p.units.push_back({u.id, u.pose});
  }
  std::vector<std::string> landmarks = config_.landmarks;
  for (const auto& m : ms)
    if (!index.count(m.target) &&
        std::find(landmarks.begin(), landmarks.end(), m.target) == landmarks.end())
      landmarks.push_back(m.target);
  for (const auto& l : landmarks) {
    index[l] = static_cast<std::uint32_t>(p.units.size() + p.landmarks.size());
    p.landmarks.push_back({l});
  }
  for (const auto& m : ms) {
    auto f = index.find(m.header.unit);
    if (f == index.end() || f->second >= p.units.size()) continue;
    p.measurements.push_back(
        {f->second, index.at(m.target), m.rho, m.theta, m.sigma_rho, m.sigma_theta, m.header.t});
    p.t_s = std::max(p.t_s, m.header.t);
  }
  return p;
}

hal::Result<estimation::Solution> BaseStation::solve(
    const std::vector<transport::Measurement>& ms) {
  return estimator_.solve(problem_of(ms));
}

hal::Result<estimation::Solution> BaseStation::solve_now() {
  const double horizon = seconds(clock_.now()) - config_.window_s;
  for (auto& [unit, q] : window_)
    while (!q.empty() && q.front().m.header.t < horizon) {
      pop_window(unit, q);
      ++stats_.window_evicted;
    }
  const std::vector<transport::Measurement> ms = window();
  auto problem = problem_of(ms);
  const auto wall0 = std::chrono::steady_clock::now();
  auto s = estimator_.solve(problem);
  if (!s) {
    ++stats_.solve_failures;
    log_(log::LogLevel::warn, "base",
         fmt::format("estimator {}: {}", estimator_.name(), s.error().describe()));
    return s;
  }
  ++stats_.solves;
  last_solve_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  last_problem_ = problem;
  last_ = *s;
  publish_poses(problem, *s);
  if (config_.assignment.enabled) remember_estimates(problem, *s);
  return s;
}

// Whatever the plugin returned: a NaN or infinite pose is never published as an estimate.
static bool finite(const geometry::PoseGaussian& g) {
  return std::isfinite(g.mean.x_mm) && std::isfinite(g.mean.y_mm) &&
         std::isfinite(g.mean.phi_rad) && g.cov.allFinite();
}

void BaseStation::remember_estimates(const estimation::Problem& p, const estimation::Solution& s) {
  const double t = seconds(clock_.now());
  for (std::size_t i = 0; i < p.units.size(); ++i) {
    if (s.units[i].resolution == estimation::Resolution::unresolved || !finite(s.units[i].pose))
      continue;
    seen_[p.units[i].id] = {s.units[i].pose,
                            s.units[i].resolution == estimation::Resolution::full_pose, t};
  }
  // Landmarks too: a unit assigned to one gets a pointing hint towards it.
  for (std::size_t i = 0; i < p.landmarks.size() && i < s.landmarks.size(); ++i) {
    if (s.landmarks[i].resolution == estimation::Resolution::unresolved ||
        !s.landmarks[i].position.mean.allFinite() || !s.landmarks[i].position.cov.allFinite())
      continue;
    geometry::PoseGaussian g;
    g.mean = {s.landmarks[i].position.mean.x(), s.landmarks[i].position.mean.y(), 0.0};
    g.cov = Eigen::Matrix3d::Zero();
    g.cov.topLeftCorner<2, 2>() = s.landmarks[i].position.cov;
    seen_[p.landmarks[i].id] = {g, false, t};
  }
}

std::optional<HintNode> BaseStation::hint_node(const std::string& id, double now) const {
  for (const auto& u : config_.units)
    if (u.id == id && u.pose)
      return HintNode{
          u.pose->mean.x_mm, u.pose->mean.y_mm, u.pose->mean.phi_rad, u.pose->cov, true, 0.0};
  auto f = seen_.find(id);
  if (f == seen_.end()) return std::nullopt;
  const auto& g = f->second.pose;
  return HintNode{g.mean.x_mm, g.mean.y_mm,           g.mean.phi_rad,
                  g.cov,       f->second.has_heading, now - f->second.t};
}

void BaseStation::reassign() {
  const auto& ac = config_.assignment;
  const double now = seconds(clock_.now());
  std::vector<NodeState> nodes;
  std::vector<AssignedUnit> units;
  for (const auto& u : config_.units) {
    NodeState n;
    n.id = u.id;
    n.known = u.pose.has_value();
    if (u.pose) {
      n.has_position = n.has_heading = true;
      n.x_mm = u.pose->mean.x_mm;
      n.y_mm = u.pose->mean.y_mm;
      n.sigma_mm = std::sqrt(std::max(0.0, u.pose->cov.topLeftCorner<2, 2>().trace()));
    } else if (auto f = seen_.find(u.id); f != seen_.end()) {
      n.has_position = true;
      n.has_heading = f->second.has_heading;
      n.x_mm = f->second.pose.mean.x_mm;
      n.y_mm = f->second.pose.mean.y_mm;
      // An estimate the estimator no longer updates ages at the fastest the robots drive.
      n.sigma_mm =
          std::hypot(std::sqrt(std::max(0.0, f->second.pose.cov.topLeftCorner<2, 2>().trace())),
                     ac.max_speed_mm_s * (now - f->second.t));
    }
    if (auto w = window_.find(u.id); w != window_.end())
      for (auto h = w->second.rbegin(); h != w->second.rend(); ++h)
        if (std::find(n.ranged.begin(), n.ranged.end(), h->m.target) == n.ranged.end())
          n.ranged.push_back(h->m.target);
    nodes.push_back(n);
    auto cur = assigned_.find(u.id);
    units.push_back({u.id, u.targets, cur != assigned_.end() ? cur->second : u.targets});
  }
  const auto lists = assign_targets(units, nodes, ac);
  ++stats_.assignments;
  bool changed = false;
  for (std::size_t i = 0; i < units.size(); ++i) {
    auto& slot = assigned_[units[i].id];
    if (slot != lists[i]) {
      if (!slot.empty() || !lists[i].empty()) ++stats_.retargets;
      slot = lists[i];
      changed = true;
    }
  }
  if (!changed) return;
  // Facing pairs follow the new targets (§5.3.1); the schedule goes out now.
  next_schedule_ = clock_.now();
}

// The unit's last good pose again, flagged stale with its own time, instead of a non-finite one.
void BaseStation::refuse_non_finite(const std::string& id) {
  const auto n = ++stats_.non_finite;
  if ((n & (n - 1)) == 0)
    log_(log::LogLevel::warn, "base",
         fmt::format("estimator {}: a non-finite pose for {} was not published ({} so far); "
                     "{}",
                     estimator_.name(), id, n,
                     last_good_.count(id) ? "its last good pose is sent again, flagged stale"
                                          : "it has no good pose yet"));
  auto f = last_good_.find(id);
  if (f == last_good_.end()) return;
  transport::PoseEstimate msg = f->second;
  msg.header.seq = pose_seq_++;
  msg.stale = true;
  if (transport_.publish(msg)) ++stats_.poses_published;
}

void BaseStation::publish_poses(const estimation::Problem& p, const estimation::Solution& s) {
  for (std::size_t i = 0; i < p.units.size(); ++i) {
    const auto& e = s.units[i];
    if (e.non_finite || (e.resolution != estimation::Resolution::unresolved && !finite(e.pose))) {
      refuse_non_finite(p.units[i].id);
      continue;
    }
    if (e.resolution == estimation::Resolution::unresolved) continue;
    transport::PoseEstimate msg;
    msg.header = {p.units[i].id, epoch_, pose_seq_++, seconds(clock_.now())};
    msg.x = e.pose.mean.x_mm;
    msg.y = e.pose.mean.y_mm;
    msg.phi = e.pose.mean.phi_rad;
    msg.has_orientation = e.resolution == estimation::Resolution::full_pose;
    msg.known = p.units[i].pose.has_value();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) msg.cov[static_cast<std::size_t>(3 * r + c)] = e.pose.cov(r, c);
    if (!msg.has_orientation) {
      msg.phi = 0;
      msg.cov = {
          e.pose.cov(0, 0), e.pose.cov(0, 1), 0, e.pose.cov(1, 0), e.pose.cov(1, 1), 0, 0, 0, 0};
    }
    last_good_[p.units[i].id] = msg;
    if (transport_.publish(msg)) ++stats_.poses_published;
  }
}

// Each assigned (unit, target) pair's pointing hint, worked out once per schedule.
std::optional<transport::PointingHint> BaseStation::cached_hint(HintCache& hints,
                                                                const std::string& unit,
                                                                const std::string& target,
                                                                double t) {
  const auto key = std::pair{unit, target};
  if (auto f = hints.find(key); f != hints.end()) return f->second;
  std::optional<transport::PointingHint> h;
  const auto u = hint_node(unit, t), g = hint_node(target, t);
  if (u && g) h = pointing_hint(*u, *g, config_.assignment.max_speed_mm_s);
  ++(h ? stats_.hints_sent : stats_.hints_withheld);
  if (!h)
    ++(!u || !u->has_heading ? stats_.hints_no_heading
       : !g                  ? stats_.hints_no_target
                             : stats_.hints_too_vague);
  return hints[key] = h;
}

void BaseStation::assigned_schedules(double t, long long k0, SlotsByUnit& per_unit) {
  const double slot = config_.slot_s;
  HintCache hints;
  // Targets assigned: only a pair that ranges each other can face each other (§5.3.1; a
  // unit's LiDAR fires only at its current target). Such a pair takes turns, slot by slot
  // (the lower id the even slots), each slot's end a guard; every other target is open in
  // every slot. Whole-unit groups would close a unit's LiDAR for all its targets whenever
  // any one of them faces it (four groups: 25 % of the time for every target).
  // A unit with no list fires at any of its targets, so it may face anyone: it gets the odd
  // slots, one such unit at a time, and whoever ranges it the even ones.
  auto targets_of = [&](const std::string& id) -> const std::vector<std::string>* {
    auto a = assigned_.find(id);
    return a == assigned_.end() || a->second.empty() ? nullptr : &a->second;
  };
  std::vector<std::string> listless;
  for (const auto& u : config_.units)
    if (!targets_of(u.id)) listless.push_back(u.id);
  for (const auto& u : config_.units) {
    const auto* mine = targets_of(u.id);
    for (int k = 0; k < config_.horizon_slots; ++k) {
      const long long n = k0 + k;
      const double start = static_cast<double>(n) * slot;
      if (!mine) {
        const auto turn = static_cast<std::size_t>(
            std::find(listless.begin(), listless.end(), u.id) - listless.begin());
        if (n % 2 == 1 &&
            static_cast<std::size_t>((n / 2) % static_cast<long long>(listless.size())) == turn)
          per_unit[u.id].push_back({"", start, start + slot * (1.0 - kGuardFraction)});
        continue;
      }
      for (const auto& target : *mine) {
        const auto* theirs = targets_of(target);
        const bool any =
            !theirs && std::find(listless.begin(), listless.end(), target) != listless.end();
        const bool facing =
            any || (theirs && std::find(theirs->begin(), theirs->end(), u.id) != theirs->end());
        const int side = any ? 0 : (u.id < target ? 0 : 1);
        if (facing && (n + side) % 2 != 0) continue;
        const double end = start + slot * (facing ? 1.0 - kGuardFraction : 1.0);
        per_unit[u.id].push_back({target, start, end, cached_hint(hints, u.id, target, t)});
      }
    }
  }
}

void BaseStation::group_schedules(long long k0, SlotsByUnit& per_unit) {
  const double slot = config_.slot_s;
  // No assignment: whole-unit groups take turns, slot by slot.
  for (int k = 0; k < config_.horizon_slots; ++k) {
    const long long n = k0 + k;
    const auto& group =
        groups_[static_cast<std::size_t>(n % static_cast<long long>(groups_.size()))];
    const double start = static_cast<double>(n) * slot;
    // With a single group nobody faces anybody: the slots join up without guards.
    const double end = start + slot * (groups_.size() == 1 ? 1.0 : 1.0 - kGuardFraction);
    for (const auto& id : group) per_unit[id].push_back({"", start, end});
  }
}

void BaseStation::publish_schedules(hal::TimePoint now) {
  if (!config_.schedule_enabled || (!config_.assignment.enabled && groups_.empty())) return;
  const double t = seconds(now);
  const double slot = config_.slot_s;
  const auto k0 = static_cast<long long>(std::floor(t / slot));
  SlotsByUnit per_unit;
  if (config_.assignment.enabled)
    assigned_schedules(t, k0, per_unit);
  else
    group_schedules(k0, per_unit);
  last_schedules_ = per_unit;
  for (auto& [id, slots] : per_unit) {
    transport::Schedule s;
    s.header = {id, epoch_, schedule_seq_++, t};
    s.slots = std::move(slots);
    if (transport_.publish(s)) ++stats_.schedules_published;
  }
}

hal::TimePoint BaseStation::step() {
  transport_.poll(std::chrono::milliseconds(0));
  const auto now = clock_.now();
  if (now >= next_schedule_) {
    publish_schedules(now);
    // Republish well before the horizon runs out, so a lost schedule costs nothing.
    next_schedule_ = now + secs(config_.slot_s * std::max(1, config_.horizon_slots / 2));
  }
  if (now >= next_solve_) {
    (void)solve_now();
    next_solve_ = now + secs(1.0 / config_.rate_hz);
  }
  if (config_.assignment.enabled && now >= next_assignment_) {
    reassign();
    next_assignment_ = now + secs(config_.assignment.period_s);
    if (now >= next_schedule_) {  // a changed assignment goes out at once
      publish_schedules(now);
      next_schedule_ = now + secs(config_.slot_s * std::max(1, config_.horizon_slots / 2));
    }
  }
  if (!config_.assignment.enabled) return std::min(next_schedule_, next_solve_);
  return std::min({next_schedule_, next_solve_, next_assignment_});
}

}  // namespace swarmloc::base
