#include "swarmloc/base/config.hpp"

#include <fmt/format.h>

#include <cmath>
#include <set>

#include "swarmloc/config/yaml_reader.hpp"
#include "swarmloc/estimation/validate.hpp"
#include "swarmloc/transport/messages.hpp"

namespace swarmloc::base {

using hal::ErrorKind;

hal::Status BaseConfig::validate() const {
  const std::string src = source.empty() ? std::string("base config") : source.string();
  auto bad = [&](const std::string& key, const std::string& why) {
    return hal::make_error(ErrorKind::invalid_argument, fmt::format("{}: {}: {}", src, key, why));
  };
  if (!transport::is_valid_id(swarm))
    return bad("swarm", fmt::format("'{}' is not a valid id", swarm));
  SWARMLOC_TRY(transport.validate(src));
  if (!(time_max_error_ms > 0 && time_max_error_ms <= 60000))
    return bad("time.max_error_ms", "must be in (0, 60000] ms");
  if (!(rate_hz > 0 && rate_hz <= 100)) return bad("rate_hz", "must be in (0, 100]");
  if (!(window_s > 0 && window_s <= 86400)) return bad("window_s", "must be in (0, 86400] s");
  if (max_measurements < 1) return bad("max_measurements", "must be >= 1");
  if (!(max_future_s > 0 && max_future_s <= 3600))
    return bad("max_future_s", "must be in (0, 3600]");
  if (max_new_landmarks > 1000) return bad("max_new_landmarks", "must be in 0..1000");
  if (units.size() + landmarks.size() + max_new_landmarks > estimation::kMaxNodes)
    return bad(
        "units",
        fmt::format("{} units, {} landmarks and max_new_landmarks {}: more than the {} "
                    "nodes one problem may have",
                    units.size(), landmarks.size(), max_new_landmarks, estimation::kMaxNodes));
  if (!(slot_s > 0.02))
    return bad("schedule.slot_s", "must be > 0.02 (a LiDAR reading takes up to 20 ms)");
  if (!(slot_s <= 60)) return bad("schedule.slot_s", "must be at most 60 s");
  if (horizon_slots < 1 || horizon_slots > static_cast<int>(transport::kMaxScheduleSlots))
    return bad("schedule.horizon_slots",
               fmt::format("must be in 1..{}", transport::kMaxScheduleSlots));
  if (assignment.enabled) {
    SWARMLOC_TRY(assignment.validate(src));
    // One slot per assigned target per horizon slot must fit in one schedule message.
    if (static_cast<std::size_t>(horizon_slots * assignment.targets_per_unit) >
        transport::kMaxScheduleSlots)
      return bad("assignment.targets_per_unit",
                 fmt::format("times schedule.horizon_slots must be at most {}",
                             transport::kMaxScheduleSlots));
  }
  if (units.empty()) return bad("units", "at least one unit is needed");
  std::set<std::string> ids;
  for (std::size_t i = 0; i < units.size(); ++i) {
    if (!transport::is_valid_id(units[i].id))
      return bad(fmt::format("units[{}].id", i),
                 fmt::format("'{}' is not a valid id", units[i].id));
    if (!ids.insert(units[i].id).second)
      return bad(fmt::format("units[{}].id", i), fmt::format("duplicate '{}'", units[i].id));
  }
  for (std::size_t i = 0; i < landmarks.size(); ++i) {
    if (!transport::is_valid_id(landmarks[i]))
      return bad(fmt::format("landmarks[{}]", i),
                 fmt::format("'{}' is not a valid id", landmarks[i]));
    if (!ids.insert(landmarks[i]).second)
      return bad(fmt::format("landmarks[{}]", i),
                 fmt::format("'{}' is already a unit or landmark", landmarks[i]));
  }
  for (std::size_t i = 0; i < units.size(); ++i)
    for (std::size_t j = 0; j < units[i].targets.size(); ++j)
      if (!ids.count(units[i].targets[j]))
        return bad(fmt::format("units[{}].targets[{}]", i, j),
                   fmt::format("'{}' is neither a unit nor a landmark", units[i].targets[j]));
  return {};
}

namespace {

using config::Range;
using config::Section;

void parse_time(const Section& root, BaseConfig& c) {
  const auto t = root.section("time", {"source", "max_error_ms"});
  t.get("source", c.time_source, timesync::kTimeSources);
  t.get("max_error_ms", c.time_max_error_ms);
}

void parse_schedule(const Section& root, BaseConfig& c) {
  const auto s = root.section("schedule", {"slot_s", "horizon_slots", "enabled"});
  s.get("slot_s", c.slot_s);
  s.get("horizon_slots", c.horizon_slots);
  s.get("enabled", c.schedule_enabled);
}

void parse_assignment(const Section& root, BaseConfig& c) {
  const auto a = root.section(
      "assignment", {"enabled", "targets_per_unit", "period_s", "min_range_mm", "max_range_mm",
                     "clearance_mm", "hysteresis", "max_speed_mm_s", "lost_sigma_mm"});
  if (!a.present()) return;
  auto& ac = c.assignment;
  ac.enabled = true;  // a section given turns it on unless it says enabled: false
  a.get("enabled", ac.enabled);
  a.get("targets_per_unit", ac.targets_per_unit);
  a.get("period_s", ac.period_s);
  a.get("min_range_mm", ac.min_range_mm);
  a.get("max_range_mm", ac.max_range_mm);
  a.get("clearance_mm", ac.clearance_mm);
  a.get("hysteresis", ac.hysteresis);
  a.get("max_speed_mm_s", ac.max_speed_mm_s);
  a.get("lost_sigma_mm", ac.lost_sigma_mm);
}

std::vector<std::string> ids(const config::Reader& r, const YAML::Node& n,
                             const std::string& path) {
  if (!n.IsSequence()) r.fail(n, path, "expected a list of ids");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n.size(); ++i)
    out.push_back(r.text(n[i], fmt::format("{}[{}]", path, i)));
  return out;
}

BaseUnit parse_unit(const Section& u) {
  BaseUnit out;
  out.id = u.text("id");
  bool known = u.has("pose");  // a pose makes a unit known unless it says known: false
  u.get("known", known);
  if (known) {
    if (!u.has("pose")) u.fail("pose", "a known unit needs pose: [x_mm, y_mm, phi_rad]");
    const auto p = u.reader().numbers(u.at("pose"), u.path("pose"), 3, "[x_mm, y_mm, phi_rad]");
    geometry::PoseGaussian g;
    g.mean = {p[0], p[1], p[2]};
    if (u.has("cov")) {
      const auto v = u.reader().numbers(u.at("cov"), u.path("cov"), 3, "[var_x, var_y, var_phi]");
      g.cov = Eigen::Vector3d(v[0], v[1], v[2]).asDiagonal();
    }
    out.pose = g;
  }
  if (u.has("targets")) out.targets = ids(u.reader(), u.at("targets"), u.path("targets"));
  return out;
}

void parse_units(const Section& root, BaseConfig& c) {
  const YAML::Node us = root.at("units");
  if (!us.IsSequence())
    root.fail("units", "missing or not a list of {id, known, pose, cov, targets}");
  for (std::size_t i = 0; i < us.size(); ++i)
    c.units.push_back(parse_unit(Section(root.reader(), us[i], fmt::format("units[{}]", i),
                                         {"id", "known", "pose", "cov", "targets"})));
}

BaseConfig parse_base(const config::Reader& r, const YAML::Node& doc) {
  const Section root(
      r, doc, "",
      {"swarm", "transport", "estimator", "rate_hz", "window_s", "max_measurements", "max_future_s",
       "max_new_landmarks", "schedule", "units", "landmarks", "assignment", "time"});
  BaseConfig c;
  c.source = r.file();
  root.get("swarm", c.swarm);
  root.get("rate_hz", c.rate_hz);
  root.get("window_s", c.window_s);
  root.get("max_measurements", c.max_measurements);
  root.get("max_future_s", c.max_future_s);
  root.get("max_new_landmarks", c.max_new_landmarks);
  c.transport = transport::parse_transport(root);
  parse_time(root, c);
  parse_schedule(root, c);
  parse_assignment(root, c);
  parse_units(root, c);
  if (root.has("landmarks")) c.landmarks = ids(r, root.at("landmarks"), "landmarks");
  auto sel = plugin_host::estimator_selection_from_yaml(doc, r.file());
  if (!sel) throw config::ParseError{sel.error().message};
  c.estimator = std::move(sel).value();
  // Ranges and cross-key rules are validate()'s (also run on configs built in code); its
  // error gets the line of the key it names.
  if (auto ok = c.validate(); !ok) throw config::ParseError{r.locate(doc, ok.error()).message};
  return c;
}

}  // namespace

// Every yaml-cpp exception (a mapping used as a key, found by fuzz/fuzz_base_config.cpp, once
// terminated the process) becomes an error naming the file and line (parse_document).
hal::Result<BaseConfig> parse_base_config(std::string_view yaml_text, std::string_view source) {
  return config::parse_document<BaseConfig>(yaml_text, std::string(source), parse_base);
}

hal::Result<BaseConfig> load_base_config(const std::filesystem::path& file) {
  const auto text = config::read_text_file(file);
  if (!text)
    return text.error().with_context(fmt::format("cannot open base config '{}'", file.string()));
  return parse_base_config(*text, file.string());
}

nlohmann::json base_config_json(const BaseConfig& c) {
  using nlohmann::json;
  json units = json::array();
  for (const auto& u : c.units) {
    json ju = {{"id", u.id}, {"known", u.pose.has_value()}, {"targets", u.targets}};
    if (u.pose) {
      const auto& g = *u.pose;
      ju["pose"] = {g.mean.x_mm, g.mean.y_mm, g.mean.phi_rad};
      ju["cov"] = {g.cov(0, 0), g.cov(1, 1), g.cov(2, 2)};
    }
    units.push_back(std::move(ju));
  }
  const auto& a = c.assignment;
  return {
      {"swarm", c.swarm},
      {"estimator",
       {{"plugin", c.estimator.plugin},
        {"params", json::parse(c.estimator.params_json, nullptr, false)}}},
      {"rate_hz", c.rate_hz},
      // A static network's window is unbounded in the simulator (1e6 s): a day is as good.
      {"window_s", std::min(c.window_s, 86400.0)},
      {"max_measurements", c.max_measurements},
      {"max_future_s", c.max_future_s},
      {"max_new_landmarks", c.max_new_landmarks},
      {"schedule",
       {{"slot_s", c.slot_s}, {"horizon_slots", c.horizon_slots}, {"enabled", c.schedule_enabled}}},
      {"assignment",
       {{"enabled", a.enabled},
        {"targets_per_unit", a.targets_per_unit},
        {"period_s", a.period_s},
        {"min_range_mm", a.min_range_mm},
        {"max_range_mm", a.max_range_mm},
        {"clearance_mm", a.clearance_mm},
        {"hysteresis", a.hysteresis},
        {"max_speed_mm_s", a.max_speed_mm_s},
        {"lost_sigma_mm", a.lost_sigma_mm}}},
      {"units", units},
      {"landmarks", c.landmarks}};
}

}  // namespace swarmloc::base
