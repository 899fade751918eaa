#include "swarmloc/view/snapshot.hpp"

#include <algorithm>
#include <cmath>

#include "swarmloc/jsonfmt/jsonfmt.hpp"

namespace swarmloc::view {

namespace {

using nlohmann::json;

json pose_json(const transport::PoseEstimate& p, double now_s) {
  json j{{"x_mm", p.x},
         {"y_mm", p.y},
         {"phi_rad", p.has_orientation ? json(p.phi) : json(nullptr)},
         // The 2x2 position block, row-major without the repeated term: xx, xy, yy.
         {"cov", {p.cov[0], p.cov[1], p.cov[4]}},
         {"sigma_phi_rad",
          p.has_orientation ? json(std::sqrt(std::max(0.0, p.cov[8]))) : json(nullptr)},
         {"t_s", p.header.t},
         {"age_s", now_s - p.header.t},
         {"seq", p.header.seq},
         {"published", true}};
  if (p.stale) j["stale"] = true;
  return j;
}

// A known unit before the base published anything: the pose base.yaml gives it.
json given_pose_json(const geometry::PoseGaussian& g) {
  return {{"x_mm", g.mean.x_mm},
          {"y_mm", g.mean.y_mm},
          {"phi_rad", g.mean.phi_rad},
          {"cov", {g.cov(0, 0), g.cov(0, 1), g.cov(1, 1)}},
          {"sigma_phi_rad", std::sqrt(std::max(0.0, g.cov(2, 2)))},
          {"published", false}};
}

// Who may fire now: the targets of the unit's published slots that hold `now_s` ("*": any of
// its targets), and when its next slot opens.
json lidar_json(const std::vector<transport::ScheduleSlot>* slots, double now_s) {
  json targets = json::array();
  std::optional<double> next;
  if (slots)
    for (const auto& s : *slots) {
      if (s.start <= now_s && now_s < s.end) {
        const std::string t = s.target.empty() ? "*" : s.target;
        if (std::find(targets.begin(), targets.end(), t) == targets.end()) targets.push_back(t);
      } else if (s.start > now_s && (!next || s.start < *next)) {
        next = s.start;
      }
    }
  return {{"scheduled", slots != nullptr},
          {"may_fire", !targets.empty()},
          {"targets", targets},
          {"next_slot_in_s", next ? json(*next - now_s) : json(nullptr)}};
}

json stats_json(const base::BaseStats& st, std::size_t window) {
  return {{"received", st.received},
          {"accepted", st.accepted},
          {"duplicates", st.duplicates},
          {"stale", st.stale},
          {"implausible", st.implausible},
          {"future", st.future},
          {"too_old", st.too_old},
          {"unknown_unit", st.unknown_unit},
          {"unknown_target", st.unknown_target},
          {"window", window},
          {"window_full", st.window_full},
          {"solves", st.solves},
          {"solve_failures", st.solve_failures},
          {"non_finite", st.non_finite},
          {"poses_published", st.poses_published},
          {"schedules_published", st.schedules_published}};
}

}  // namespace

json SnapshotBuilder::build(const base::BaseStation& station, const SnapshotExtras& extras) {
  const auto& cfg = station.config();
  const double now = extras.now_s;
  const auto& poses = station.published_poses();
  const auto& schedules = station.published_schedules();
  const auto& sync = station.time_server().units();
  const auto& full = station.stats().window_full_by_unit;
  json units = json::array();
  for (const auto& u : cfg.units) {
    json j{{"id", u.id}, {"known", u.pose.has_value()}};
    const auto p = poses.find(u.id);
    if (p != poses.end())
      j["pose"] = pose_json(p->second, now);
    else
      j["pose"] = u.pose ? given_pose_json(*u.pose) : json(nullptr);
    UnitTrack& track = tracks_[u.id];
    if (auto t = extras.truth_units.find(u.id); t != extras.truth_units.end()) {
      const auto& q = t->second;
      j["truth"] = {{"x_mm", q.x_mm}, {"y_mm", q.y_mm}, {"phi_rad", q.phi_rad}};
      if (p != poses.end() && !u.pose) {
        const double err = std::hypot(p->second.x - q.x_mm, p->second.y - q.y_mm);
        j["error_mm"] = err;
        auto& e = track.errors;
        if (!e.empty() && now < e.back().first) e.clear();  // the clock went back: a new run
        if (e.empty() || now - e.back().first >= limits_.error_every_s) e.emplace_back(now, err);
        while (e.size() > limits_.error_points) e.pop_front();
      }
    }
    if (!track.errors.empty()) {
      json h = json::array();
      for (const auto& [t, err] : track.errors) h.push_back({t, err});
      j["error_history"] = std::move(h);
    }
    const auto assigned = station.assignment().find(u.id);
    j["targets"] = assigned != station.assignment().end() ? assigned->second : u.targets;
    const auto s = schedules.find(u.id);
    j["lidar"] = lidar_json(s == schedules.end() ? nullptr : &s->second, now);
    // The link as the base sees it: what it accepted (a rate over the last rate_window_s,
    // from this builder's own samples), gaps and repeats, the window's share.
    const auto st = station.sequences().stats(u.id, transport::MessageKind::measurement);
    auto& acc = track.accepted;
    if (!acc.empty() && now < acc.back().first) acc.clear();
    acc.emplace_back(now, st.accepted);
    while (acc.size() > 2 && acc[1].first <= now - limits_.rate_window_s) acc.pop_front();
    const double dt = now - acc.front().first;
    if (st.accepted > track.last_accepted) track.last_seen_s = now;
    track.last_accepted = st.accepted;
    const auto lost = full.find(u.id);
    j["link"] = {
        {"accepted", st.accepted},
        {"rate_hz",
         dt > 0 ? json(static_cast<double>(st.accepted - acc.front().second) / dt) : json(nullptr)},
        {"last_seen_age_s", track.last_seen_s >= 0 ? json(now - track.last_seen_s) : json(nullptr)},
        {"epoch", st.epoch},
        {"missing", st.missing},
        {"late", st.late},
        {"duplicates", st.duplicates},
        {"stale", st.stale},
        {"implausible", st.implausible},
        {"restarts", st.restarts},
        {"interleaved", st.interleaved},
        {"abandoned", st.abandoned},
        {"window", station.window_share(u.id)},
        {"window_full", lost == full.end() ? 0 : lost->second}};
    const auto y = sync.find(u.id);
    j["sync"] = y == sync.end() ? json(nullptr) : sync_json(y->second, now);
    if (auto r = extras.runtime.find(u.id); r != extras.runtime.end()) j["runtime"] = r->second;
    units.push_back(std::move(j));
  }

  // Landmarks: the estimate of the newest solution, and the truth where the caller has it.
  json landmarks = json::array();
  const auto& problem = station.last_problem();
  const auto& solution = station.last_solution();
  for (std::size_t i = 0; i < problem.landmarks.size(); ++i) {
    const auto& id = problem.landmarks[i].id;
    json l{{"id", id}};
    if (solution && i < solution->landmarks.size() &&
        solution->landmarks[i].resolution != estimation::Resolution::unresolved &&
        !solution->landmarks[i].non_finite) {
      const auto& g = solution->landmarks[i].position;
      l["x_mm"] = g.mean.x();
      l["y_mm"] = g.mean.y();
      l["cov"] = {g.cov(0, 0), g.cov(0, 1), g.cov(1, 1)};
    }
    if (auto t = extras.truth_landmarks.find(id); t != extras.truth_landmarks.end())
      l["truth"] = {{"x_mm", t->second.x()}, {"y_mm", t->second.y()}};
    landmarks.push_back(std::move(l));
  }
  for (const auto& [name, q] : extras.truth_landmarks) {
    const std::string& id = name;
    if (std::none_of(problem.landmarks.begin(), problem.landmarks.end(),
                     [&](const auto& l) { return l.id == id; }))
      landmarks.push_back({{"id", id}, {"truth", {{"x_mm", q.x()}, {"y_mm", q.y()}}}});
  }

  // The measurements of the last recent_s, newest first, at most max_lines.
  auto recent = station.window_since(now - limits_.recent_s);
  std::sort(recent.begin(), recent.end(),
            [](const auto& a, const auto& b) { return a.header.t > b.header.t; });
  if (recent.size() > limits_.max_lines) recent.resize(limits_.max_lines);
  json lines = json::array();
  for (const auto& m : recent)
    lines.push_back({{"from", m.header.unit},
                     {"to", m.target},
                     {"age_s", now - m.header.t},
                     {"rho_mm", m.rho}});

  const auto& st = station.stats();
  return {{"version", kSnapshotVersion},
          {"source", extras.source},
          {"seq", ++seq_},
          {"t_s", now},
          {"swarm", cfg.swarm},
          {"estimator", std::string(station.estimator_name())},
          {"solve_ms", st.solves > 0 ? json(station.last_solve_s() * 1e3) : json(nullptr)},
          {"rate_hz", cfg.rate_hz},
          {"slot_s", cfg.slot_s},
          {"recent_s", limits_.recent_s},
          {"units", std::move(units)},
          {"landmarks", std::move(landmarks)},
          {"measurements", std::move(lines)},
          {"base", stats_json(st, station.window_size())},
          {"transport", extras.transport}};
}

json sync_json(const timesync::UnitSyncInfo& i, double now_s) {
  const auto& r = i.report;
  return {{"synced", r.synced},
          {"offset_s", r.offset_s},
          {"sigma_ms", r.sigma_s * 1e3},
          {"rtt_ms", r.rtt_s * 1e3},
          {"drift_ppm", r.drift_ppm},
          {"sample_age_s", r.age_s},
          {"samples", r.samples},
          {"requests", i.requests},
          {"last_request_age_s", now_s - i.last_request_s}};
}

json snapshot_json(const base::BaseStation& station, const SnapshotExtras& extras) {
  return SnapshotBuilder().build(station, extras);
}

std::string snapshot_text(const json& snapshot) {
  return jsonfmt::dump(snapshot);
}

}  // namespace swarmloc::view
