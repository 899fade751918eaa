#include "swarmloc/sim/scenario.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <random>
#include <set>

#include "faults_yaml.hpp"
#include "swarmloc/config/yaml_reader.hpp"
#include "swarmloc/plugin_host/config.hpp"

namespace swarmloc::sim {

using geometry::distance;
using geometry::Pose2;
using geometry::wrap_angle;

std::string_view to_string(ExperimentKind k) noexcept {
  switch (k) {
    case ExperimentKind::stationary_grid:
      return "stationary_grid";
    case ExperimentKind::tracking:
      return "tracking";
    case ExperimentKind::inter_calibration:
      return "inter_calibration";
    case ExperimentKind::network:
      return "network";
    case ExperimentKind::swarm:
      return "swarm";
  }
  return "unknown";
}

namespace {

using hal::ErrorKind;

using config::ParseError;

// The scenario's own shapes (positions, poses, ids, colours, noise) on top of the reader.
struct Ctx : config::Reader {
  double number_or(const YAML::Node& parent, const std::string& key, const std::string& path,
                   double fallback) const {
    const YAML::Node n = parent[key];
    return n.IsDefined() ? number(n, path + "." + key) : fallback;
  }
  // A key that must be > 0; absent, the fallback (0: the key is required).
  double positive(const YAML::Node& parent, const std::string& key, const std::string& path,
                  double fallback) const {
    const YAML::Node n = parent[key];
    if (!n.IsDefined() && !(fallback > 0)) fail(parent, path + "." + key, "missing (a number > 0)");
    return n.IsDefined() ? number(n, path + "." + key, config::Range::above(0)) : fallback;
  }
  Eigen::Vector2d vec2(const YAML::Node& n, const std::string& path) const {
    auto v = numbers(n, path, 2, "[x, y] in mm");
    return {v[0], v[1]};
  }
  geometry::Pose2 pose(const YAML::Node& n, const std::string& path) const {
    auto v = numbers(n, path, 3, "[x, y, phi] (mm, mm, rad)");
    return {v[0], v[1], v[2]};
  }
  std::string id(const YAML::Node& n, const std::string& path) const {
    std::string s = text(n, path);
    const bool ok = !s.empty() && s.size() <= 32 && std::all_of(s.begin(), s.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
    });
    if (!ok) fail(n, path, fmt::format("'{}' is not an id (1-32 of [A-Za-z0-9_-])", s));
    return s;
  }
  sensing::InterpolatedTable table(const YAML::Node& n, const std::string& path) const {
    if (!n.IsSequence()) fail(n, path, "expected a list of [distance_mm, sigma] pairs");
    std::vector<sensing::InterpolatedTable::Point> pts;
    for (std::size_t i = 0; i < n.size(); ++i) {
      auto p = numbers(n[i], fmt::format("{}[{}]", path, i), 2, "[distance_mm, sigma]");
      if (!(p[1] > 0)) fail(n[i], fmt::format("{}[{}]", path, i), "sigma must be > 0");
      pts.push_back({p[0], p[1]});
    }
    auto t = sensing::InterpolatedTable::create(std::move(pts), path);
    if (!t) fail(n, path, t.error().message);
    return *t;
  }
  Hsv colour(const YAML::Node& n, const std::string& path) const {
    if (n.IsSequence()) {
      auto v = numbers(n, path, 3, "a colour name or [h, s, v] (h 0..179)");
      if (v[0] < 0 || v[0] > 179 || v[1] < 0 || v[1] > 255 || v[2] < 0 || v[2] > 255)
        fail(n, path, "h must be in [0, 179], s and v in [0, 255]");
      return {static_cast<int>(v[0]), static_cast<int>(v[1]), static_cast<int>(v[2])};
    }
    auto c = colour_by_name(text(n, path));
    if (!c) fail(n, path, c.error().message);
    return *c;
  }
  LandmarkLook look(const YAML::Node& parent, const std::string& path) const {
    LandmarkLook l;
    const YAML::Node c = parent["colours"];
    if (c.IsDefined()) {
      if (!c.IsSequence() || c.size() != 2) fail(c, path + ".colours", "expected [top, bottom]");
      l.top = colour(c[0], path + ".colours[0]");
      l.bottom = colour(c[1], path + ".colours[1]");
    }
    l.radius_mm = positive(parent, "radius_mm", path, kLandmarkRadiusMm);
    l.height_mm = positive(parent, "height_mm", path, kLandmarkHeightMm);
    return l;
  }
  UnitNoise noise(const YAML::Node& n, const std::string& path) const {
    if (!n.IsDefined()) return *noise_preset("thesis-S2");
    if (n.IsScalar()) {
      auto p = noise_preset(n.Scalar());
      if (!p) fail(n, path, p.error().message);
      return *p;
    }
    keys(n, path,
         {"preset", "lidar_k", "lidar_b_cm", "lidar_sigma_cm", "angle_sigma_rad",
          "weak_return_rate"});
    UnitNoise u = *noise_preset("thesis-S2");
    if (n["preset"]) {
      auto p = noise_preset(text(n["preset"], path + ".preset"));
      if (!p) fail(n["preset"], path + ".preset", p.error().message);
      u = *p;
    }
    u.lidar.k = positive(n, "lidar_k", path, u.lidar.k);
    u.lidar.b = number_or(n, "lidar_b_cm", path, u.lidar.b);
    if (n["lidar_sigma_cm"])
      u.lidar.sigma_cm = table(n["lidar_sigma_cm"], path + ".lidar_sigma_cm");
    if (n["angle_sigma_rad"])
      u.angle.sigma_rad = table(n["angle_sigma_rad"], path + ".angle_sigma_rad");
    u.weak_return_rate = number_or(n, "weak_return_rate", path, u.weak_return_rate);
    if (u.weak_return_rate < 0 || u.weak_return_rate > 1)
      fail(n["weak_return_rate"], path + ".weak_return_rate", "must be in [0, 1]");
    u.name = "custom";
    return u;
  }
};

RobotSpec parse_robot(const Ctx& c, const YAML::Node& n, const std::string& path) {
  c.keys(n, path, {"id", "carries", "mount_mm", "path"});
  RobotSpec r;
  r.id = c.id(n["id"], path + ".id");
  r.carries = c.id(n["carries"], path + ".carries");
  if (n["mount_mm"]) r.mount_mm = c.vec2(n["mount_mm"], path + ".mount_mm");
  const YAML::Node p = n["path"];
  const std::string pp = path + ".path";
  if (!p.IsDefined()) c.fail(n, pp, "missing");
  c.keys(p, pp,
         {"waypoints", "zigzag", "max_speed_mm_s", "accel_mm_s2", "turn_rate_rad_s", "dwell_s"});
  r.profile.max_speed_mm_s = c.positive(p, "max_speed_mm_s", pp, r.profile.max_speed_mm_s);
  r.profile.accel_mm_s2 = c.positive(p, "accel_mm_s2", pp, r.profile.accel_mm_s2);
  r.profile.turn_rate_rad_s = c.positive(p, "turn_rate_rad_s", pp, r.profile.turn_rate_rad_s);
  r.profile.dwell_s = c.number_or(p, "dwell_s", pp, r.profile.dwell_s);
  if (p["waypoints"] && p["zigzag"]) c.fail(p, pp, "give either waypoints or zigzag, not both");
  if (p["waypoints"]) {
    const YAML::Node w = p["waypoints"];
    if (!w.IsSequence()) c.fail(w, pp + ".waypoints", "expected a list of [x, y]");
    for (std::size_t i = 0; i < w.size(); ++i)
      r.waypoints.push_back(c.vec2(w[i], fmt::format("{}.waypoints[{}]", pp, i)));
  } else if (p["zigzag"]) {
    const YAML::Node z = p["zigzag"];
    const std::string zp = pp + ".zigzag";
    c.keys(z, zp, {"start", "leg_mm", "step_mm", "legs"});
    const Eigen::Vector2d start = c.vec2(z["start"], zp + ".start");
    const double leg = c.positive(z, "leg_mm", zp, 0), step = c.positive(z, "step_mm", zp, 0);
    const int legs = c.integer(z["legs"], zp + ".legs", 1, 1000);
    auto path_or = Path::zigzag(start, leg, step, legs, r.profile);
    if (!path_or) c.fail(z, zp, path_or.error().message);
    r.waypoints = path_or->waypoints();
  } else {
    c.fail(p, pp, "needs waypoints or zigzag");
  }
  auto check = Path::create(r.waypoints, r.profile);
  if (!check) c.fail(p, pp, check.error().message);
  return r;
}

Experiment parse_experiment(const Ctx& c, const YAML::Node& n) {
  const std::string path = "experiment";
  Experiment e;
  if (!n.IsDefined()) return e;
  c.keys(n, path,
         {"kind", "landmark", "grid", "measurements_per_position", "max_range_mm", "robot",
          "speeds_mm_s", "sample_hz", "known", "unknown", "measurement_counts", "rounds",
          "duration_s"});
  const std::string kind = c.text(n["kind"], path + ".kind");
  if (kind == "stationary_grid")
    e.kind = ExperimentKind::stationary_grid;
  else if (kind == "tracking")
    e.kind = ExperimentKind::tracking;
  else if (kind == "inter_calibration")
    e.kind = ExperimentKind::inter_calibration;
  else if (kind == "network")
    e.kind = ExperimentKind::network;
  else if (kind == "swarm")
    e.kind = ExperimentKind::swarm;
  else
    c.fail(
        n["kind"], path + ".kind",
        fmt::format("'{}' unknown (stationary_grid, tracking, inter_calibration, network, swarm)",
                    kind));
  if (n["landmark"]) e.landmark = c.id(n["landmark"], path + ".landmark");
  if (n["grid"]) {
    const YAML::Node g = n["grid"];
    c.keys(g, path + ".grid", {"x0", "dx", "nx", "y0", "dy", "ny"});
    e.x0 = c.number(g["x0"], path + ".grid.x0");
    e.y0 = c.number(g["y0"], path + ".grid.y0");
    e.dx = c.positive(g, "dx", path + ".grid", 609.6);
    e.dy = c.positive(g, "dy", path + ".grid", 609.6);
    e.nx = c.integer(g["nx"], path + ".grid.nx", 1, 1000);
    e.ny = c.integer(g["ny"], path + ".grid.ny", 1, 1000);
  }
  if (n["measurements_per_position"])
    e.measurements_per_position =
        c.integer(n["measurements_per_position"], path + ".measurements_per_position", 1, 100000);
  e.max_range_mm = c.positive(n, "max_range_mm", path, e.max_range_mm);
  if (n["robot"]) e.robot = c.id(n["robot"], path + ".robot");
  if (n["speeds_mm_s"]) {
    e.speeds_mm_s =
        c.numbers(n["speeds_mm_s"], path + ".speeds_mm_s", 0, "a list of speeds in mm/s");
    for (double s : e.speeds_mm_s)
      if (!(s > 0)) c.fail(n["speeds_mm_s"], path + ".speeds_mm_s", "speeds must be > 0");
  }
  e.sample_hz = c.positive(n, "sample_hz", path, e.sample_hz);
  if (n["known"]) e.known = c.id(n["known"], path + ".known");
  if (n["unknown"]) e.unknown = c.id(n["unknown"], path + ".unknown");
  if (n["measurement_counts"]) {
    const YAML::Node m = n["measurement_counts"];
    if (!m.IsSequence()) c.fail(m, path + ".measurement_counts", "expected a list of integers");
    for (std::size_t i = 0; i < m.size(); ++i)
      e.measurement_counts.push_back(
          c.integer(m[i], fmt::format("{}.measurement_counts[{}]", path, i), 1, 1000000));
  }
  if (n["rounds"]) e.rounds = c.integer(n["rounds"], path + ".rounds", 1, 1000000);
  e.duration_s = c.number_or(n, "duration_s", path, 0.0);
  // Required fields per kind.
  auto need = [&](bool ok, const char* what) {
    if (!ok) c.fail(n, path, fmt::format("kind {} needs {}", kind, what));
  };
  switch (e.kind) {
    case ExperimentKind::stationary_grid:
      need(!e.landmark.empty() && e.nx > 0, "landmark and grid");
      break;
    case ExperimentKind::tracking:
      need(!e.robot.empty() && !e.speeds_mm_s.empty(), "robot and speeds_mm_s");
      break;
    case ExperimentKind::inter_calibration:
      need(!e.known.empty() && !e.unknown.empty() && !e.measurement_counts.empty(),
           "known, unknown and measurement_counts");
      break;
    case ExperimentKind::network:
      break;
    case ExperimentKind::swarm:
      need(e.duration_s > 0, "duration_s > 0");
      break;
  }
  return e;
}

void parse_name(const Ctx& c, const YAML::Node& root, Scenario& s) {
  s.name = c.text(root["name"], "name");
  if (s.name.empty() || std::any_of(s.name.begin(), s.name.end(), [](char ch) {
        return !(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' ||
                 ch == '.');
      }))
    c.fail(root["name"], "name",
           fmt::format("'{}' is not a scenario name ([A-Za-z0-9._-])", s.name));
  if (root["description"]) s.description = c.text(root["description"], "description");
  if (root["seed"])
    s.seed = static_cast<std::uint64_t>(c.integer(root["seed"], "seed", 0, 2147483647));
}

void parse_room(const Ctx& c, const YAML::Node& r, Room& room) {
  c.keys(r, "world.room", {"x_min", "y_min", "x_max", "y_max", "reflectance", "wall", "floor"});
  room.x_min = c.number(r["x_min"], "world.room.x_min");
  room.y_min = c.number(r["y_min"], "world.room.y_min");
  room.x_max = c.number(r["x_max"], "world.room.x_max");
  room.y_max = c.number(r["y_max"], "world.room.y_max");
  if (room.x_max <= room.x_min || room.y_max <= room.y_min)
    c.fail(r, "world.room", "max must exceed min");
  room.reflectance = c.positive(r, "reflectance", "world.room", room.reflectance);
  if (r["wall"]) room.wall = c.colour(r["wall"], "world.room.wall");
  if (r["floor"]) room.floor = c.colour(r["floor"], "world.room.floor");
}

void parse_camera(const Ctx& c, const YAML::Node& cam, CameraModel& camera) {
  c.keys(cam, "world.camera", {"width", "height", "hfov_deg", "height_mm", "noise_sigma"});
  if (cam["width"])
    camera.width =
        static_cast<std::uint32_t>(c.integer(cam["width"], "world.camera.width", 16, 8192));
  if (cam["height"])
    camera.height =
        static_cast<std::uint32_t>(c.integer(cam["height"], "world.camera.height", 16, 8192));
  if (camera.width % 2)
    c.fail(cam["width"], "world.camera.width", "must be even (UYVY pairs pixels)");
  if (cam["hfov_deg"]) {
    const double h =
        c.number(cam["hfov_deg"], "world.camera.hfov_deg", config::Range{1, 179, true, true});
    camera.hfov_rad = h * std::numbers::pi / 180.0;
  }
  camera.height_mm = c.number_or(cam, "height_mm", "world.camera", camera.height_mm);
  camera.noise_sigma = c.number_or(cam, "noise_sigma", "world.camera", camera.noise_sigma);
}

void parse_world(const Ctx& c, const YAML::Node& w, Scenario& s) {
  if (!w) return;
  c.keys(w, "world", {"tile_mm", "room", "camera"});
  if (w["tile_mm"] && std::abs(c.number(w["tile_mm"], "world.tile_mm") - kTileMm) > 1e-9)
    c.fail(w["tile_mm"], "world.tile_mm", "the floor grid is the thesis's 304.8 mm tile");
  if (const YAML::Node r = w["room"]) parse_room(c, r, s.room);
  if (const YAML::Node cam = w["camera"]) parse_camera(c, cam, s.camera);
}

// Unit and landmark ids share one name space (targets, carriers and experiments name either).
struct Ids {
  const Ctx& c;
  std::set<std::string> seen;
  void add(const YAML::Node& n, const std::string& path, const std::string& id) {
    if (!seen.insert(id).second) c.fail(n, path, fmt::format("id '{}' used twice", id));
  }
};

UnitSpec parse_unit(const Ctx& c, const YAML::Node& n, const std::string& p, Ids& ids) {
  c.keys(n, p,
         {"id", "pose", "known", "colours", "radius_mm", "height_mm", "noise", "servo_zero_step",
          "camera_latency_ms", "camera_latency_jitter_ms"});
  UnitSpec u;
  u.id = c.id(n["id"], p + ".id");
  ids.add(n["id"], p + ".id", u.id);
  if (n["pose"]) u.pose = c.pose(n["pose"], p + ".pose");
  if (n["known"]) u.known = c.boolean(n["known"], p + ".known");
  u.look = c.look(n, p);
  u.noise = c.noise(n["noise"], p + ".noise");
  if (n["servo_zero_step"])
    u.noise.servo_zero_step =
        static_cast<int>(c.integer(n["servo_zero_step"], p + ".servo_zero_step", 0, 4095));
  if (n["camera_latency_ms"])
    u.noise.camera_latency_ms =
        c.number(n["camera_latency_ms"], p + ".camera_latency_ms", config::Range::closed(0, 500));
  if (n["camera_latency_jitter_ms"])
    u.noise.camera_latency_jitter_ms =
        c.number(n["camera_latency_jitter_ms"], p + ".camera_latency_jitter_ms",
                 config::Range::closed(0, 50));
  return u;
}

LandmarkSpec parse_landmark(const Ctx& c, const YAML::Node& n, const std::string& p, Ids& ids) {
  c.keys(n, p, {"id", "position", "colours", "radius_mm", "height_mm"});
  LandmarkSpec l;
  l.id = c.id(n["id"], p + ".id");
  ids.add(n["id"], p + ".id", l.id);
  if (n["position"]) l.position = c.vec2(n["position"], p + ".position");
  l.look = c.look(n, p);
  return l;
}

void parse_bodies(const Ctx& c, const YAML::Node& root, Scenario& s, Ids& ids) {
  if (const YAML::Node us = root["units"]) {
    if (!us.IsSequence()) c.fail(us, "units", "expected a list");
    for (std::size_t i = 0; i < us.size(); ++i)
      s.units.push_back(parse_unit(c, us[i], fmt::format("units[{}]", i), ids));
  }
  if (const YAML::Node ls = root["landmarks"]) {
    if (!ls.IsSequence()) c.fail(ls, "landmarks", "expected a list");
    for (std::size_t i = 0; i < ls.size(); ++i)
      s.landmarks.push_back(parse_landmark(c, ls[i], fmt::format("landmarks[{}]", i), ids));
  }
  if (const YAML::Node rs = root["robots"]) {
    if (!rs.IsSequence()) c.fail(rs, "robots", "expected a list");
    std::set<std::string> carried;
    for (std::size_t i = 0; i < rs.size(); ++i) {
      const std::string p = fmt::format("robots[{}]", i);
      RobotSpec r = parse_robot(c, rs[i], p);
      const YAML::Node carries = rs[i]["carries"];
      if (!ids.seen.count(r.carries))
        c.fail(carries, p + ".carries", fmt::format("'{}' is no unit or landmark", r.carries));
      if (!carried.insert(r.carries).second)
        c.fail(carries, p + ".carries", fmt::format("'{}' already rides a robot", r.carries));
      s.robots.push_back(std::move(r));
    }
  }
}

Trial parse_trial(const Ctx& c, const YAML::Node& n, const std::string& p,
                  const std::vector<UnitSpec>& units) {
  c.keys(n, p, {"name", "poses", "approx_poses"});
  Trial t;
  t.name = c.id(n["name"], p + ".name");
  for (const char* key : {"poses", "approx_poses"}) {
    const YAML::Node m = n[key];
    if (!m.IsDefined()) continue;
    if (!m.IsMap()) c.fail(m, p + "." + key, "expected a map of unit id to [x, y, phi]");
    for (const auto& kv : m) {
      const std::string uid = c.text(kv.first, p + "." + key);
      const std::string up = fmt::format("{}.{}.{}", p, key, uid);
      if (std::none_of(units.begin(), units.end(), [&](const auto& u) { return u.id == uid; }))
        c.fail(kv.first, up, "no such unit");
      (std::string(key) == "poses" ? t.poses : t.approx_poses)[uid] = c.pose(kv.second, up);
    }
  }
  return t;
}

void parse_trials(const Ctx& c, const YAML::Node& ts, Scenario& s) {
  if (!ts) return;
  if (!ts.IsSequence()) c.fail(ts, "trials", "expected a list");
  for (std::size_t i = 0; i < ts.size(); ++i)
    s.trials.push_back(parse_trial(c, ts[i], fmt::format("trials[{}]", i), s.units));
}

void parse_swarm(const Ctx& c, const YAML::Node& w, Scenario& s) {
  if (!w) return;
  c.keys(w, "swarm", {"count", "known", "area", "speed_mm_s", "waypoints", "seed"});
  SwarmSpec sw;
  sw.count = static_cast<int>(c.integer(w["count"], "swarm.count", 2, 1000));
  sw.known = static_cast<int>(c.integer(w["known"], "swarm.known", 1, sw.count - 1));
  auto a = c.numbers(w["area"], "swarm.area", 4, "[x_min, y_min, x_max, y_max] in mm");
  if (a[2] <= a[0] || a[3] <= a[1]) c.fail(w["area"], "swarm.area", "max must exceed min");
  sw.x_min = a[0];
  sw.y_min = a[1];
  sw.x_max = a[2];
  sw.y_max = a[3];
  sw.speed_mm_s = c.positive(w, "speed_mm_s", "swarm", sw.speed_mm_s);
  if (w["waypoints"])
    sw.waypoints = static_cast<int>(c.integer(w["waypoints"], "swarm.waypoints", 2, 10000));
  sw.seed = w["seed"]
                ? static_cast<std::uint64_t>(c.integer(w["seed"], "swarm.seed", 0, 2147483647))
                : s.seed;
  s.swarm = sw;
}

void parse_estimator(const Ctx& c, const YAML::Node& est, Scenario& s) {
  if (!est) return;
  c.keys(est, "estimator", {"plugin", "params"});
  EstimatorChoice choice;
  choice.plugin =
      c.id(est["plugin"], "estimator.plugin");  // a library name: libswarmloc_estimator_<plugin>.so
  if (const YAML::Node p = est["params"]; p && !p.IsNull()) {
    if (!p.IsMap()) c.fail(p, "estimator.params", "expected a map of plugin parameters");
    choice.params_json = plugin_host::yaml_to_json(p);
  }
  s.estimator = std::move(choice);
}

void parse_deployment(const Ctx& c, const YAML::Node& d, Scenario& s) {
  if (!d) return;
  if (d.IsScalar()) {
    if (d.Scalar() != "ideal") c.fail(d, "deployment", "expected a map or 'ideal'");
    s.deployment = DeploymentSpec::ideal();
    return;
  }
  c.keys(d, "deployment", {"clock_offset_s", "clock_drift_ppm", "latency_ms", "jitter_ms", "loss"});
  auto& dp = s.deployment;
  auto bounded = [&](const char* key, double& v, double hi) {
    if (d[key])
      v = c.number(d[key], std::string("deployment.") + key, config::Range::closed(0, hi));
  };
  bounded("clock_offset_s", dp.clock_offset_s, 24 * 3600.0);
  bounded("clock_drift_ppm", dp.clock_drift_ppm, 1000.0);
  bounded("latency_ms", dp.latency_ms, 1000.0);
  bounded("jitter_ms", dp.jitter_ms, 1000.0);
  bounded("loss", dp.loss, 0.5);
}

void parse_faults_of(const Ctx& c, const YAML::Node& f, Scenario& s) {
  if (!f) return;
  s.faults = detail::parse_fault_list(c, f);  // fault injection (faults.hpp)
  if (s.swarm) return;  // generated swarm units are named only when the world is built
  std::vector<std::string> unit_ids;
  for (const auto& u : s.units) unit_ids.push_back(u.id);
  if (auto ok = check_fault_units(s.faults, unit_ids); !ok) throw ParseError{ok.error().message};
}

// The experiment names units, landmarks and robots declared above it.
void check_experiment_refs(const Ctx& c, const YAML::Node& root, const Scenario& s,
                           const Ids& ids) {
  const Experiment& e = s.experiment;
  auto exists = [&](const std::string& id, const char* key) {
    if (!id.empty() && !ids.seen.count(id))
      c.fail(root["experiment"][key], std::string("experiment.") + key,
             fmt::format("'{}' is no unit or landmark", id));
  };
  exists(e.landmark, "landmark");
  exists(e.known, "known");
  exists(e.unknown, "unknown");
  if (!e.robot.empty() && std::none_of(s.robots.begin(), s.robots.end(),
                                       [&](const auto& r) { return r.id == e.robot; }))
    c.fail(root["experiment"]["robot"], "experiment.robot",
           fmt::format("'{}' is no robot", e.robot));
}

Scenario parse(const Ctx& c, const YAML::Node& root) {
  c.keys(root, "",
         {"name", "description", "seed", "world", "units", "landmarks", "robots", "trials", "swarm",
          "experiment", "estimator", "faults", "deployment"});
  Scenario s;
  Ids ids{c, {}};
  parse_name(c, root, s);
  parse_world(c, root["world"], s);
  parse_bodies(c, root, s, ids);
  parse_trials(c, root["trials"], s);
  parse_swarm(c, root["swarm"], s);
  parse_estimator(c, root["estimator"], s);
  parse_deployment(c, root["deployment"], s);
  parse_faults_of(c, root["faults"], s);
  s.experiment = parse_experiment(c, root["experiment"]);
  check_experiment_refs(c, root, s, ids);
  return s;
}

}  // namespace

hal::Result<Scenario> parse_scenario(std::string_view yaml_text,
                                     const std::filesystem::path& name_for_errors) {
  return config::parse_document<Scenario>(yaml_text, name_for_errors.string(),
                                          [&](const config::Reader& r, const YAML::Node& root) {
                                            Scenario s = parse(Ctx{r}, root);
                                            s.file = name_for_errors;
                                            return s;
                                          });
}

hal::Result<Scenario> load_scenario(const std::filesystem::path& file) {
  const auto text = config::read_text_file(file);
  if (!text)
    return text.error().with_context(fmt::format("{}: cannot open scenario file", file.string()));
  return parse_scenario(*text, file);
}

hal::Result<Scenario> find_scenario(std::string_view name_or_file,
                                    const std::vector<std::filesystem::path>& search_dirs) {
  const std::filesystem::path p(name_or_file);
  std::error_code ec;
  if (std::filesystem::is_regular_file(p, ec)) return load_scenario(p);
  std::string looked;
  for (const auto& d : search_dirs) {
    const auto f = d / (std::string(name_or_file) + ".yaml");
    if (std::filesystem::is_regular_file(f, ec)) return load_scenario(f);
    looked += (looked.empty() ? "" : ", ") + f.string();
  }
  return hal::make_error(
      ErrorKind::not_found,
      fmt::format("scenario '{}' not found (looked in: {})", name_or_file, looked));
}

hal::Result<World> Scenario::build_world(std::size_t trial,
                                         std::optional<double> robot_speed_mm_s) const {
  World w(room, camera);
  const Trial* t = trials.empty() ? nullptr : &trials[std::min(trial, trials.size() - 1)];
  auto carrier_for = [&](const std::string& id) -> hal::Result<std::optional<Carrier>> {
    for (const auto& r : robots) {
      if (r.carries != id) continue;
      SpeedProfile prof = r.profile;
      if (robot_speed_mm_s) prof.max_speed_mm_s = *robot_speed_mm_s;
      SWARMLOC_TRY_ASSIGN(auto path, Path::create(r.waypoints, prof));
      return std::optional<Carrier>(Carrier{std::move(path), r.mount_mm, 0.0});
    }
    return std::optional<Carrier>{};
  };
  for (UnitSpec u : units) {
    if (t && t->poses.count(u.id)) u.pose = t->poses.at(u.id);
    SWARMLOC_TRY_ASSIGN(u.carrier, carrier_for(u.id));
    SWARMLOC_TRY(w.add_unit(std::move(u)));
  }
  for (LandmarkSpec l : landmarks) {
    SWARMLOC_TRY_ASSIGN(l.carrier, carrier_for(l.id));
    SWARMLOC_TRY(w.add_landmark(std::move(l)));
  }
  if (swarm) {
    // Generated swarm: the first `known` units stand still as anchors on a ring, the rest
    // drive random waypoint tours through the area.
    std::mt19937_64 rng(swarm->seed);
    std::uniform_real_distribution<double> ux(swarm->x_min, swarm->x_max),
        uy(swarm->y_min, swarm->y_max), uphi(-std::numbers::pi, std::numbers::pi);
    // Every unit's (top, bottom) pair is distinct and never one colour twice: a single-colour
    // landmark's detector locks onto the lower half of any landmark with that colour below
    // (a same-coloured block half the height, seen as one twice as far), and the swarm's
    // first palette measured 13-16 % of its readings on the wrong unit that way. Orange sits
    // 12 hue units from red, too near for the ±5 colour boxes under shading: left out.
    // 6 colours give 30 distinct ordered pairs; beyond that, pairs repeat.
    static constexpr std::array<const char*, 6> kPalette{"red",    "green",   "blue",
                                                         "yellow", "magenta", "cyan"};
    // U01..U99, or as many digits as the count has (U001..U100), so ids sort as numbers.
    const int digits = std::max(2, static_cast<int>(std::to_string(swarm->count).size()));
    for (int i = 0; i < swarm->count; ++i) {
      UnitSpec u;
      u.id = fmt::format("U{:0{}d}", i + 1, digits);
      const auto n = kPalette.size(), ui = static_cast<std::size_t>(i);
      u.look.top = *colour_by_name(kPalette[ui % n]);
      u.look.bottom = *colour_by_name(kPalette[(ui % n + 1 + (ui / n) % (n - 1)) % n]);
      u.noise = *noise_preset(i % 2 ? "thesis-S1" : "thesis-S2");
      u.known = i < swarm->known;
      if (u.known) {
        const double a = 2 * std::numbers::pi * i / swarm->known;
        const double cx = 0.5 * (swarm->x_min + swarm->x_max),
                     cy = 0.5 * (swarm->y_min + swarm->y_max);
        u.pose = {cx + 0.45 * (swarm->x_max - swarm->x_min) * std::cos(a),
                  cy + 0.45 * (swarm->y_max - swarm->y_min) * std::sin(a),
                  wrap_angle(a + std::numbers::pi)};
      } else {
        std::vector<Eigen::Vector2d> wp;
        for (int k = 0; k < swarm->waypoints; ++k) wp.push_back({ux(rng), uy(rng)});
        SpeedProfile prof;
        prof.max_speed_mm_s = swarm->speed_mm_s;
        SWARMLOC_TRY_ASSIGN(auto path, Path::create(std::move(wp), prof));
        u.carrier = Carrier{std::move(path), {0.0, 0.0}, 0.0};
        u.pose.phi_rad = uphi(rng);
      }
      SWARMLOC_TRY(w.add_unit(std::move(u)));
    }
  }
  return w;
}

}  // namespace swarmloc::sim
