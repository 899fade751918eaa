#include "swarmloc/runtime/config.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>

#include "swarmloc/lidar_lite_v3/lidar_lite_v3.hpp"
#include "swarmloc/sensing/sensor_characterization.hpp"
#include "swarmloc/transport/messages.hpp"

namespace swarmloc::runtime {

namespace {

using hal::ErrorKind;

}  // namespace

std::string_view to_string(EndpointScheme scheme) noexcept {
  return config::name_of(kEndpointSchemes, scheme);
}

std::string Endpoint::str() const {
  std::string s = std::string(to_string(scheme)) + ":" + path;
  char sep = '?';
  for (const auto& [k, v] : params) {
    s += sep + k + "=" + v;
    sep = '&';
  }
  return s;
}

hal::Result<Endpoint> parse_endpoint(std::string_view text, std::string_view what) {
  const auto colon = text.find(':');
  if (colon == std::string_view::npos)
    return hal::make_error(
        ErrorKind::invalid_argument,
        fmt::format(
            "{}: '{}' is not an endpoint (scheme:path, e.g. serial:/dev/ttyUSB0?baud=1000000, "
            "i2c:/dev/i2c-1, mcp2221:, v4l2:/dev/video0, sim:)",
            what, text));
  Endpoint e;
  const std::string_view scheme = text.substr(0, colon);
  const auto* known = std::find_if(std::begin(kEndpointSchemes), std::end(kEndpointSchemes),
                                   [&](const auto& n) { return n.name == scheme; });
  if (known == std::end(kEndpointSchemes))
    return hal::make_error(
        ErrorKind::invalid_argument,
        fmt::format("{}: unknown endpoint scheme '{}' (serial, i2c, mcp2221, v4l2, sim)", what,
                    scheme));
  e.scheme = known->value;
  std::string_view rest = text.substr(colon + 1);
  const auto q = rest.find('?');
  e.path = std::string(rest.substr(0, q));
  if (q != std::string_view::npos) {
    std::string_view query = rest.substr(q + 1);
    while (!query.empty()) {
      const auto amp = query.find('&');
      const std::string_view kv = query.substr(0, amp);
      const auto eq = kv.find('=');
      if (eq == std::string_view::npos || eq == 0)
        return hal::make_error(
            ErrorKind::invalid_argument,
            fmt::format("{}: parameter '{}' in '{}' must be key=value", what, kv, text));
      e.params[std::string(kv.substr(0, eq))] = std::string(kv.substr(eq + 1));
      if (amp == std::string_view::npos) break;
      query = query.substr(amp + 1);
    }
  }
  using enum EndpointScheme;
  if ((e.scheme == serial || e.scheme == i2c || e.scheme == v4l2) && e.path.empty())
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("{}: endpoint '{}' needs a device path", what, text));
  return e;
}

hal::Status UnitConfig::validate() const {
  const std::string src = source.empty() ? std::string("unit config") : source.string();
  auto bad = [&](const std::string& key, const std::string& why) {
    return hal::make_error(ErrorKind::invalid_argument, fmt::format("{}: {}: {}", src, key, why));
  };
  if (!transport::is_valid_id(unit))
    return bad("unit", fmt::format("'{}' is not a valid id (1-32 of A-Z a-z 0-9 _ -)", unit));
  if (!transport::is_valid_id(swarm))
    return bad("swarm", fmt::format("'{}' is not a valid id", swarm));
  SWARMLOC_TRY(transport.validate(src));
  if (servo_id < 0 || servo_id > 252) return bad("servo.id", "must be in 0..252");
  if (zero_step < 0 || zero_step > 4095) return bad("servo.zero_step", "must be in 0..4095");
  if (!(lidar_rate_hz > 0 && lidar_rate_hz <= 500))
    return bad("lidar.rate_hz", "must be in (0, 500]");
  if (lidar_model)
    if (auto s = lidar_model->validate(); !s) return bad("lidar.model", s.error().message);
  lidar::LidarConfig lidar_config;
  lidar_config.address = lidar_address;
  if (auto s = lidar::validate(lidar_config); !s) return bad("lidar.address", s.error().message);
  if (!(encoder_rate_hz > 0 && encoder_rate_hz <= 1000))
    return bad("encoder_rate_hz", "must be in (0, 1000]");
  if (!(detector_rate_hz > 0 && detector_rate_hz <= 120))
    return bad("detector.rate_hz", "must be in (0, 120]");
  if (acquire_iterations < 1 || acquire_iterations > 50)
    return bad("detector.acquire_iterations", "must be in 1..50");
  if (auto s = detector.validate(); !s) return bad("detector", s.error().message);
  if (landmark)
    if (auto s = landmark->validate(); !s) return bad("landmark", s.error().message);
  if (auto s = controller.validate(); !s) return bad("controller", s.error().message);
  if (camera_width < 16 || camera_height < 16)
    return bad("camera.width", "camera size must be at least 16x16");
  // p_c is a column of the frames it was measured on: at another width it aims elsewhere.
  if (camera_image_width && *camera_image_width != camera_width)
    return bad("camera.image_width",
               fmt::format("p_c (camera.centre_column_px) was measured on {} px wide frames but "
                           "camera.width is {}: measure it again at this width (swarmloc camera "
                           "calibrate-centre --config ... --write)",
                           *camera_image_width, camera_width));
  // V4L2 exposure is in 100 µs units: below 0.1 ms the camera would be told 0 (no exposure).
  if (!(exposure_ms >= 0.1 && exposure_ms < 1000))
    return bad("camera.exposure_ms", "must be in [0.1, 1000) ms");
  if (camera_reopen_after_timeouts < 0 || camera_reopen_after_timeouts > 1000)
    return bad("camera.reopen_after_timeouts",
               "must be in 0..1000 (timeouts in a row before a reopen; 0 = never)");
  // Stamp minus mid-exposure: negative would be a driver stamping before the exposure started;
  // beyond a second no camera delivers, it is a unit mistake (seconds for milliseconds).
  if (camera_latency_ms && !(*camera_latency_ms > -1000 && *camera_latency_ms < 1000))
    return bad("camera.latency_ms",
               "must be in (-1000, 1000) ms (stamp minus mid-exposure, `swarmloc camera latency`)");
  if (readings_per_target < 1) return bad("measure.readings_per_target", "must be >= 1");
  if (lock_frames < 1) return bad("measure.lock_frames", "must be >= 1");
  if (!(lock_error_rad > 0)) return bad("measure.lock_error_rad", "must be > 0");
  if (!(target_timeout_s > 0 && target_timeout_s <= 3600))
    return bad("measure.target_timeout_s", "must be in (0, 3600] s");
  if (targets.empty()) return bad("targets", "at least one target is needed");
  // TimeSyncConfig::validate("") says ".time.<key>: why": named "<src>: time.<key>" like the rest.
  if (auto t = time.validate(""); !t)
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("{}: {}", src, t.error().message.substr(1)));
  std::set<std::string> seen;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const auto key = fmt::format("targets[{}]", i);
    if (!transport::is_valid_id(targets[i].id))
      return bad(key + ".id", fmt::format("'{}' is not a valid id", targets[i].id));
    if (targets[i].id == unit) return bad(key + ".id", "a unit cannot measure itself");
    if (!seen.insert(targets[i].id).second)
      return bad(key + ".id", fmt::format("duplicate target '{}'", targets[i].id));
    if (!(targets[i].radius_mm >= 0)) return bad(key + ".radius_mm", "must be >= 0");
    if (auto s = targets[i].colours.validate(); !s) return bad(key, s.error().message);
  }
  return {};
}

namespace {

using config::Range;
using config::Section;

// The endpoint key of a device section; an empty string keeps the default (sim:).
void read_endpoint(const Section& s, Endpoint& out) {
  std::string text;
  s.get("endpoint", text);
  if (text.empty()) return;
  auto e = parse_endpoint(text, s.reader().where(s.at("endpoint"), s.path("endpoint")));
  if (!e) throw config::ParseError{e.error().message};
  out = std::move(e).value();
}

// A σ over distance: one number (the same everywhere) or [[distance_mm, value], ...].
sensing::InterpolatedTable read_table(const config::Reader& r, const YAML::Node& n,
                                      const std::string& key) {
  std::vector<sensing::InterpolatedTable::Point> pts;
  if (n.IsScalar()) {
    pts.push_back({0.0, r.number(n, key, Range::above(0))});
  } else if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) {
      const auto at = fmt::format("{}[{}]", key, i);
      const auto p = r.numbers(n[i], at, 2, "[distance_mm, value]");
      if (!(p[1] > 0)) r.fail(n[i], at, fmt::format("the value must be > 0, got {}", p[1]));
      pts.push_back({p[0], p[1]});
    }
  } else {
    r.fail(n, key, "expected a number or a list of [distance_mm, value]");
  }
  auto t = sensing::InterpolatedTable::create(std::move(pts), key);
  if (!t) r.fail(n, key, t.error().message);
  return std::move(t).value();
}

void parse_servo(const Section& root, UnitConfig& c) {
  const auto s = root.section("servo", {"endpoint", "id", "zero_step", "profile_velocity"});
  read_endpoint(s, c.servo_endpoint);
  s.get("id", c.servo_id);
  s.get("zero_step", c.zero_step);
  s.get("profile_velocity", c.servo_profile_velocity);
}

sensing::LidarModel parse_lidar_model(const Section& m) {
  sensing::LidarModel model;
  model.k = m.number("k", {}, "cm per mm of the fitted model");
  model.b = m.number("b", {}, "cm offset of the fitted model");
  m.get("landmark_radius_mm", model.landmark_radius_mm);
  if (m.has("sigma_cm"))
    model.sigma_cm = read_table(m.reader(), m.at("sigma_cm"), m.path("sigma_cm"));
  return model;
}

constexpr config::Name<GpioStartLevel> kStartLevels[] = {
    {"as_is", GpioStartLevel::as_is}, {"on", GpioStartLevel::on}, {"off", GpioStartLevel::off}};

GpioLineConfig parse_power_en(const Section& g) {
  GpioLineConfig gl;
  gl.chip = g.text("chip", "gpiochip0, /dev/gpiochip0 or a chip label");
  if (gl.chip.empty()) g.fail("chip", "must not be empty");
  g.require("line", "line offset on the chip");
  g.get("line", gl.line);
  g.get("active_low", gl.active_low);
  g.get("start", gl.start, kStartLevels);
  return gl;
}

void parse_lidar(const Section& root, UnitConfig& c) {
  const auto l = root.section(
      "lidar", {"endpoint", "address", "rate_hz", "require_schedule", "model", "power_en"});
  read_endpoint(l, c.lidar_endpoint);
  l.get("address", c.lidar_address, 0x08, 0x77);  // 7-bit I2C addresses (LIDAR-Lite manual)
  l.get("rate_hz", c.lidar_rate_hz);
  l.get("require_schedule", c.require_schedule);
  if (const auto m = l.section("model", {"unit", "k", "b", "sigma_cm", "landmark_radius_mm"});
      m.present())
    c.lidar_model = parse_lidar_model(m);
  if (const auto g = l.section("power_en", {"chip", "line", "active_low", "start"}); g.present())
    c.lidar_power_en = parse_power_en(g);
}

void parse_camera(const Section& root, UnitConfig& c) {
  const auto cam = root.section(
      "camera", {"endpoint", "width", "height", "exposure_ms", "latency_ms", "hfov_deg",
                 "centre_column_px", "image_width", "reopen_after_timeouts"});
  if (!cam.present()) return;
  read_endpoint(cam, c.camera_endpoint);
  cam.get("width", c.camera_width);
  cam.get("height", c.camera_height);
  cam.get("exposure_ms", c.exposure_ms);
  cam.get("reopen_after_timeouts", c.camera_reopen_after_timeouts);
  cam.get("latency_ms", c.camera_latency_ms);
  double hfov_deg = c.controller.hfov_rad * 180.0 / std::numbers::pi;
  cam.get("hfov_deg", hfov_deg);
  c.controller.hfov_rad = hfov_deg * std::numbers::pi / 180.0;
  c.controller.centre_column_px = (c.camera_width - 1) / 2.0;
  cam.get("centre_column_px", c.controller.centre_column_px);
  if (cam.has("image_width")) {
    std::uint32_t w = 0;
    cam.get("image_width", w, 16, 100'000);
    c.camera_image_width = w;
  }
  c.controller.image_width = static_cast<int>(c.camera_width);
}

// The runtime's detector rate and passes, and every setting of the particle detector
// (vision::ParticleDetectorConfig, thesis §3.3.2): the unit and the bring-up tools (`detect`,
// `camera calibrate-centre`, `camera latency`) run the same detector.
void parse_detector(const Section& root, UnitConfig& c) {
  const auto d = root.section("detector", {"rate_hz",
                                           "acquire_iterations",
                                           "particles",
                                           "seed",
                                           "detect_spread_px",
                                           "min_support",
                                           "line_length_ratio",
                                           "samples_per_line",
                                           "min_half_separation_px",
                                           "max_half_separation_px",
                                           "position_sigma_px",
                                           "position_sigma_size_ratio",
                                           "velocity_sigma_px",
                                           "velocity_damping",
                                           "half_separation_log_sigma",
                                           "random_fraction",
                                           "hit_weight",
                                           "miss_weight",
                                           "border_px",
                                           "detect_spread_size_ratio"});
  auto& p = c.detector;
  d.get("rate_hz", c.detector_rate_hz);
  d.get("acquire_iterations", c.acquire_iterations);
  d.get("particles", p.particles);
  d.get("seed", p.seed);
  d.get("detect_spread_px", p.detect_spread_px);
  d.get("min_support", p.min_support);
  d.get("line_length_ratio", p.line_length_ratio);
  d.get("samples_per_line", p.samples_per_line);
  d.get("min_half_separation_px", p.min_half_separation_px);
  d.get("max_half_separation_px", p.max_half_separation_px);
  d.get("position_sigma_px", p.position_sigma_px);
  d.get("position_sigma_size_ratio", p.position_sigma_size_ratio);
  d.get("velocity_sigma_px", p.velocity_sigma_px);
  d.get("velocity_damping", p.velocity_damping);
  d.get("half_separation_log_sigma", p.half_separation_log_sigma);
  d.get("random_fraction", p.random_fraction);
  d.get("hit_weight", p.hit_weight);
  d.get("miss_weight", p.miss_weight);
  d.get("border_px", p.border_px);
  d.get("detect_spread_size_ratio", p.detect_spread_size_ratio);
}

// {hue: [min, max], saturation: [min, max], value: [min, max]}, OpenCV's HSV: hue in [0, 179]
// (min > max wraps across 179 -> 0: red is [170, 8]), saturation and value in [0, 255]. A key
// left out keeps the default's range.
void read_hsv(const Section& parent, std::string_view key, vision::HsvRange& r) {
  const auto s = parent.section(key, {"hue", "saturation", "value"});
  const auto pair = [&](std::string_view k, long long hi, std::uint8_t& lo_out,
                        std::uint8_t& hi_out) {
    if (!s.has(k)) return;
    const YAML::Node n = s.at(k);
    const std::string p = s.path(k);
    if (!n.IsSequence() || n.size() != 2)
      s.reader().fail(n, p, fmt::format("expected [min, max] with values in [0, {}]", hi));
    lo_out = static_cast<std::uint8_t>(s.reader().integer(n[0], p + "[0]", 0, hi));
    hi_out = static_cast<std::uint8_t>(s.reader().integer(n[1], p + "[1]", 0, hi));
  };
  pair("hue", 179, r.h_min, r.h_max);
  pair("saturation", 255, r.s_min, r.s_max);
  pair("value", 255, r.v_min, r.v_max);
  if (auto v = r.validate(s.path()); !v) s.reader().fail(s.node(), s.path(), v.error().message);
}

// The two bands of a landmark (`upper`, `lower` of a target or of `landmark:`).
vision::LandmarkColours read_colours(const Section& s) {
  vision::LandmarkColours c;
  read_hsv(s, "upper", c.upper);
  read_hsv(s, "lower", c.lower);
  return c;
}

void parse_landmark(const Section& root, UnitConfig& c) {
  const YAML::Node n = root.at("landmark");
  if (n.IsMap() && n["detector"])
    root.reader().fail(n["detector"], "landmark.detector",
                       "the detector settings are the top-level `detector:` section (one place "
                       "for the unit and the bring-up tools): move them there");
  const auto l = root.section("landmark", {"upper", "lower"});
  if (l.present()) c.landmark = read_colours(l);
}

void parse_controller(const Section& root, UnitConfig& c) {
  const auto k =
      root.section("controller", {"dwell_ms", "search_step_deg", "predict", "lost_timeout_ms"});
  if (!k.present()) return;
  using Ms = std::chrono::duration<double, std::milli>;
  double dwell_ms = Ms(c.controller.dwell).count();
  double lost_ms = Ms(c.controller.lost_timeout).count();
  double step_deg = c.controller.search_step_rad * 180.0 / std::numbers::pi;
  k.get("dwell_ms", dwell_ms);
  k.get("lost_timeout_ms", lost_ms);
  k.get("search_step_deg", step_deg);
  k.get("predict", c.controller.predict);
  c.controller.dwell = std::chrono::duration_cast<hal::Duration>(Ms(dwell_ms));
  c.controller.lost_timeout = std::chrono::duration_cast<hal::Duration>(Ms(lost_ms));
  c.controller.search_step_rad = step_deg * std::numbers::pi / 180.0;
}

void parse_measure(const Section& root, UnitConfig& c) {
  const auto m = root.section(
      "measure", {"readings_per_target", "lock_frames", "lock_error_rad", "target_timeout_s"});
  m.get("readings_per_target", c.readings_per_target);
  m.get("lock_frames", c.lock_frames);
  m.get("lock_error_rad", c.lock_error_rad);
  m.get("target_timeout_s", c.target_timeout_s);
}

TargetConfig parse_target(const Section& t) {
  TargetConfig out;
  out.id = t.text("id");
  t.get("radius_mm", out.radius_mm);
  out.colours = read_colours(t);
  out.colours_given = t.has("upper") || t.has("lower");
  return out;
}

void parse_targets(const Section& root, UnitConfig& c) {
  if (!root.has("targets")) return;
  const YAML::Node ts = root.at("targets");
  if (!ts.IsSequence()) root.fail("targets", "expected a list of {id, upper, lower, radius_mm}");
  for (std::size_t i = 0; i < ts.size(); ++i)
    c.targets.push_back(parse_target(Section(root.reader(), ts[i], fmt::format("targets[{}]", i),
                                             {"id", "upper", "lower", "radius_mm"})));
}

void parse_time(const Section& root, UnitConfig& c) {
  const auto t = root.section("time", {"source", "period_s", "warmup_period_s", "fast_period_s",
                                       "stale_after_s", "min_samples", "max_error_ms"});
  t.get("source", c.time.source, timesync::kTimeSources);
  t.get("period_s", c.time.period_s);
  t.get("fast_period_s", c.time.fast_period_s);
  t.get("warmup_period_s", c.time.warmup_period_s);
  t.get("stale_after_s", c.time.stale_after_s);
  t.get("max_error_ms", c.time.max_error_ms);
  int min_samples = static_cast<int>(c.time.fit.min_samples);
  t.get("min_samples", min_samples, 1, 1'000'000);
  c.time.fit.min_samples = static_cast<std::size_t>(min_samples);
}

// `characterization:` names the unit's sensor characterization, a thesis unit by name
// ("thesis-S1", "thesis-S2": the data in configs/sensors/, built in) or a file relative to this
// one. It gives the LiDAR model, the angle σ table and the zero step; `servo.zero_step` given
// here still wins (the servo can be remounted), and the model and table may not be given twice.
void parse_characterization(const Section& root, UnitConfig& c) {
  if (!root.has("characterization")) return;
  const std::string what = root.text("characterization", "thesis-S1, thesis-S2 or a file");
  hal::Result<sensing::SensorCharacterization> ch =
      what.rfind("thesis-", 0) == 0
          ? sensing::thesis_characterization(what)
          : sensing::load_characterization(c.source.empty() ? std::filesystem::path(what)
                                                            : c.source.parent_path() / what);
  if (!ch) root.fail("characterization", ch.error().describe());
  if (c.lidar_model)
    root.fail("characterization", "given with lidar.model: the model comes from one of them");
  if (root.has("angle_sigma_rad"))
    root.fail("characterization", "given with angle_sigma_rad: the table comes from one of them");
  c.lidar_model = ch->lidar;
  c.angle_sigma_rad = ch->angle.sigma_rad;
  const auto servo = root.at("servo");
  if (!servo.IsMap() || !servo["zero_step"]) c.zero_step = ch->servo_zero_step;
}

UnitConfig parse_unit(const config::Reader& r, const YAML::Node& doc) {
  const Section root(r, doc, "",
                     {"unit", "swarm", "transport", "servo", "lidar", "camera", "detector",
                      "landmark", "controller", "angle_sigma_rad", "characterization", "measure",
                      "targets", "sim", "encoder_rate_hz", "time"});
  UnitConfig c;
  c.source = r.file();
  c.unit = root.text("unit", "the unit's id, e.g. S1");
  root.get("swarm", c.swarm);
  root.get("encoder_rate_hz", c.encoder_rate_hz);
  c.transport = transport::parse_transport(root);
  parse_servo(root, c);
  parse_lidar(root, c);
  parse_camera(root, c);
  parse_detector(root, c);
  parse_landmark(root, c);
  parse_controller(root, c);
  if (root.has("angle_sigma_rad"))
    c.angle_sigma_rad = read_table(r, root.at("angle_sigma_rad"), "angle_sigma_rad");
  parse_characterization(root, c);
  parse_measure(root, c);
  parse_targets(root, c);
  parse_time(root, c);
  const auto s = root.section("sim", {"scenario", "seed"});
  s.get("scenario", c.sim_scenario);
  s.get("seed", c.sim_seed);
  if (c.lidar_model) c.lidar_model->unit = c.unit;
  // Ranges and cross-key rules are validate()'s (also run on configs built in code); its
  // error gets the line of the key it names.
  if (auto ok = c.validate(); !ok) throw config::ParseError{r.locate(doc, ok.error()).message};
  return c;
}

}  // namespace

const sensing::LidarModel& UnitConfig::lidar_model_or_default() const {
  static const sensing::LidarModel kDefault;
  return lidar_model ? *lidar_model : kDefault;
}

// Every yaml-cpp exception (a mapping used as a key, found by fuzz/fuzz_unit_config.cpp, once
// terminated the process) becomes an error naming the file and line (parse_document).
hal::Result<UnitConfig> parse_unit_config(std::string_view yaml_text, std::string_view source) {
  return config::parse_document<UnitConfig>(yaml_text, std::string(source), parse_unit);
}

hal::Result<UnitConfig> load_unit_config(const std::filesystem::path& file) {
  const auto text = config::read_text_file(file);
  if (!text)
    return text.error().with_context(fmt::format("cannot open unit config '{}'", file.string()));
  return parse_unit_config(*text, file.string());
}

}  // namespace swarmloc::runtime
