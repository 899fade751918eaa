#include "swarmloc/runtime/config.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <numbers>
#include <fstream>
#include <set>
#include <sstream>

#include "swarmloc/transport/messages.hpp"
#include "swarmloc/vision/config.hpp"

namespace swarmloc::runtime {

namespace {

using hal::ErrorKind;

constexpr std::string_view kSchemes[] = {"serial", "i2c", "mcp2221", "v4l2", "sim"};

// Reads keys of one YAML map, checking types and unknown keys; the first error wins and
// names source and key.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  hal::Error error(const std::string& key, const std::string& why) const {
    return hal::make_error(ErrorKind::invalid_argument, fmt::format("{}: {}: {}", source_, key, why));
  }

  // Fails on keys outside `allowed`.
  std::optional<hal::Error> only(const YAML::Node& map, const std::string& prefix,
                                 std::initializer_list<std::string_view> allowed) const {
    if (!map) return std::nullopt;
    if (!map.IsMap()) return error(prefix.empty() ? "(top level)" : prefix, "must be a mapping");
    for (const auto& kv : map) {
      const auto k = kv.first.as<std::string>();
      bool ok = false;
      for (auto a : allowed) ok = ok || a == k;
      if (!ok) {
        std::string list;
        for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        return error(join(prefix, k), fmt::format("unknown key (expected one of: {})", list));
      }
    }
    return std::nullopt;
  }

  template <class T>
  std::optional<hal::Error> get(const YAML::Node& map, const std::string& prefix, const char* key, T& out) const {
    if (!map || !map.IsMap()) return std::nullopt;
    const YAML::Node n = map[key];
    if (!n) return std::nullopt;
    try {
      if constexpr (std::is_same_v<T, std::string>) {
        if (!n.IsScalar()) return error(join(prefix, key), "must be a string");
      }
      out = n.as<T>();
    } catch (const YAML::Exception&) {
      return error(join(prefix, key), fmt::format("must be {}, got '{}'", type_name<T>(), n.IsScalar() ? n.Scalar() : "a collection"));
    }
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(out)) return error(join(prefix, key), "must be finite");
    }
    return std::nullopt;
  }

  std::optional<hal::Error> table(const YAML::Node& n, const std::string& key,
                                  sensors::InterpolatedTable& out) const {
    if (!n) return std::nullopt;
    std::vector<sensors::InterpolatedTable::Point> pts;
    try {
      if (n.IsScalar()) {
        pts.push_back({0.0, n.as<double>()});
      } else if (n.IsSequence()) {
        for (std::size_t i = 0; i < n.size(); ++i) {
          if (!n[i].IsSequence() || n[i].size() != 2)
            return error(fmt::format("{}[{}]", key, i), "must be [distance_mm, value]");
          pts.push_back({n[i][0].as<double>(), n[i][1].as<double>()});
        }
      } else {
        return error(key, "must be a number or a list of [distance_mm, value]");
      }
    } catch (const YAML::Exception&) {
      return error(key, "entries must be numbers");
    }
    for (const auto& p : pts)
      if (!(p.y > 0)) return error(key, fmt::format("every value must be > 0, got {}", p.y));
    auto t = sensors::InterpolatedTable::create(std::move(pts), key);
    if (!t) return error(key, t.error().message);
    out = std::move(t).value();
    return std::nullopt;
  }

  static std::string join(const std::string& prefix, std::string_view key) {
    return prefix.empty() ? std::string(key) : prefix + "." + std::string(key);
  }

 private:
  template <class T>
  static const char* type_name() {
    if constexpr (std::is_same_v<T, bool>) return "true or false";
    else if constexpr (std::is_integral_v<T>) return "an integer";
    else if constexpr (std::is_floating_point_v<T>) return "a number";
    else return "a string";
  }
  std::string source_;
};

#define SWARMLOC_CFG(expr)            \
  do {                                \
    if (auto e_ = (expr)) return *e_; \
  } while (0)

}  // namespace

std::string Endpoint::str() const {
  std::string s = scheme + ":" + path;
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
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("{}: '{}' is not an endpoint (scheme:path, e.g. serial:/dev/ttyUSB0?baud=1000000, i2c:/dev/i2c-1, mcp2221:, v4l2:/dev/video0, sim:)", what, text));
  Endpoint e;
  e.scheme = std::string(text.substr(0, colon));
  bool known = false;
  for (auto s : kSchemes) known = known || s == e.scheme;
  if (!known)
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("{}: unknown endpoint scheme '{}' (serial, i2c, mcp2221, v4l2, sim)", what, e.scheme));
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
        return hal::make_error(ErrorKind::invalid_argument,
                               fmt::format("{}: parameter '{}' in '{}' must be key=value", what, kv, text));
      e.params[std::string(kv.substr(0, eq))] = std::string(kv.substr(eq + 1));
      if (amp == std::string_view::npos) break;
      query = query.substr(amp + 1);
    }
  }
  if ((e.scheme == "serial" || e.scheme == "i2c" || e.scheme == "v4l2") && e.path.empty())
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("{}: endpoint '{}' needs a device path", what, text));
  return e;
}

hal::Status UnitConfig::validate() const {
  const std::string src = source.empty() ? std::string("unit config") : source.string();
  auto bad = [&](const std::string& key, const std::string& why) {
    return hal::make_error(ErrorKind::invalid_argument, fmt::format("{}: {}: {}", src, key, why));
  };
  if (!transport::is_valid_id(unit)) return bad("unit", fmt::format("'{}' is not a valid id (1-32 of A-Z a-z 0-9 _ -)", unit));
  if (!transport::is_valid_id(swarm)) return bad("swarm", fmt::format("'{}' is not a valid id", swarm));
  if (transport.kind != "in_process" && transport.kind != "mqtt")
    return bad("transport.kind", fmt::format("'{}' unknown (in_process, mqtt)", transport.kind));
  if (transport.port < 1 || transport.port > 65535) return bad("transport.port", "must be in 1..65535");
  if (!(transport.connect_timeout_s >= 0))
    return bad("transport.connect_timeout_s", "must be >= 0 (seconds without a first connection; 0 = wait forever)");
  SWARMLOC_TRY(transport::check_credentials(transport.credentials(), src + ": transport"));
  if (servo_id < 0 || servo_id > 252) return bad("servo.id", "must be in 0..252");
  if (zero_step < 0 || zero_step > 4095) return bad("servo.zero_step", "must be in 0..4095");
  if (!(lidar_rate_hz > 0 && lidar_rate_hz <= 500)) return bad("lidar.rate_hz", "must be in (0, 500]");
  if (auto s = lidar_model.validate(); !s) return bad("lidar.model", s.error().message);
  if (!(encoder_rate_hz > 0 && encoder_rate_hz <= 1000)) return bad("encoder_rate_hz", "must be in (0, 1000]");
  if (!(detector_rate_hz > 0 && detector_rate_hz <= 120)) return bad("detector.rate_hz", "must be in (0, 120]");
  if (acquire_iterations < 1 || acquire_iterations > 50) return bad("detector.acquire_iterations", "must be in 1..50");
  if (auto s = detector.validate(); !s) return bad("detector", s.error().message);
  if (auto s = controller.validate(); !s) return bad("controller", s.error().message);
  if (camera_width < 16 || camera_height < 16) return bad("camera.width", "camera size must be at least 16x16");
  // V4L2 exposure is in 100 µs units: below 0.1 ms the camera would be told 0 (no exposure).
  if (!(exposure_ms >= 0.1 && exposure_ms < 1000)) return bad("camera.exposure_ms", "must be in [0.1, 1000) ms");
  if (camera_reopen_after_timeouts < 0 || camera_reopen_after_timeouts > 1000)
    return bad("camera.reopen_after_timeouts", "must be in 0..1000 (timeouts in a row before a reopen; 0 = never)");
  // Stamp minus mid-exposure: negative would be a driver stamping before the exposure started;
  // beyond a second no camera delivers, it is a unit mistake (seconds for milliseconds).
  if (camera_latency_ms && !(*camera_latency_ms > -1000 && *camera_latency_ms < 1000))
    return bad("camera.latency_ms", "must be in (-1000, 1000) ms (stamp minus mid-exposure, `swarmloc camera latency`)");
  if (readings_per_target < 1) return bad("measure.readings_per_target", "must be >= 1");
  if (lock_frames < 1) return bad("measure.lock_frames", "must be >= 1");
  if (!(lock_error_rad > 0)) return bad("measure.lock_error_rad", "must be > 0");
  if (!(target_timeout_s > 0)) return bad("measure.target_timeout_s", "must be > 0");
  if (targets.empty()) return bad("targets", "at least one target is needed");
  SWARMLOC_TRY(time.validate(src));
  std::set<std::string> seen;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const auto key = fmt::format("targets[{}]", i);
    if (!transport::is_valid_id(targets[i].id)) return bad(key + ".id", fmt::format("'{}' is not a valid id", targets[i].id));
    if (targets[i].id == unit) return bad(key + ".id", "a unit cannot measure itself");
    if (!seen.insert(targets[i].id).second) return bad(key + ".id", fmt::format("duplicate target '{}'", targets[i].id));
    if (!(targets[i].radius_mm >= 0)) return bad(key + ".radius_mm", "must be >= 0");
    if (auto s = targets[i].colours.validate(); !s) return bad(key, s.error().message);
  }
  return {};
}

static hal::Result<UnitConfig> parse_unit_config_throwing(std::string_view yaml_text, std::string_view source) {
  const std::string src(source);
  Reader r(src);
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml_text));
  } catch (const YAML::Exception& e) {
    return hal::make_error(ErrorKind::invalid_argument, fmt::format("{}: not valid YAML: {}", src, e.what()));
  }
  if (!root.IsMap()) return r.error("(top level)", "must be a mapping");
  UnitConfig c;
  c.source = src;
  SWARMLOC_CFG(r.only(root, "", {"unit", "swarm", "transport", "servo", "lidar", "camera", "detector",
                                 "controller", "angle_sigma_rad", "measure", "targets", "sim", "encoder_rate_hz", "time"}));
  if (!root["unit"]) return r.error("unit", "missing (the unit's id, e.g. S1)");
  SWARMLOC_CFG(r.get(root, "", "unit", c.unit));
  SWARMLOC_CFG(r.get(root, "", "swarm", c.swarm));
  SWARMLOC_CFG(r.get(root, "", "encoder_rate_hz", c.encoder_rate_hz));

  if (const auto t = root["transport"]) {
    SWARMLOC_CFG(r.only(t, "transport", {"kind", "host", "port", "username", "password", "password_file", "ca_file",
                                         "cert_file", "key_file", "tls_version", "verify_hostname", "connect_timeout_s"}));
    SWARMLOC_CFG(r.get(t, "transport", "kind", c.transport.kind));
    SWARMLOC_CFG(r.get(t, "transport", "host", c.transport.host));
    SWARMLOC_CFG(r.get(t, "transport", "port", c.transport.port));
    SWARMLOC_CFG(r.get(t, "transport", "username", c.transport.username));
    SWARMLOC_CFG(r.get(t, "transport", "password", c.transport.password));
    SWARMLOC_CFG(r.get(t, "transport", "password_file", c.transport.password_file));
    SWARMLOC_CFG(r.get(t, "transport", "ca_file", c.transport.tls.ca_file));
    SWARMLOC_CFG(r.get(t, "transport", "cert_file", c.transport.tls.cert_file));
    SWARMLOC_CFG(r.get(t, "transport", "key_file", c.transport.tls.key_file));
    SWARMLOC_CFG(r.get(t, "transport", "tls_version", c.transport.tls.version));
    SWARMLOC_CFG(r.get(t, "transport", "verify_hostname", c.transport.tls.verify_hostname));
    SWARMLOC_CFG(r.get(t, "transport", "connect_timeout_s", c.transport.connect_timeout_s));
  }
  auto endpoint = [&](const YAML::Node& n, const std::string& key, Endpoint& out) -> std::optional<hal::Error> {
    std::string text;
    SWARMLOC_CFG(r.get(n, key, "endpoint", text));
    if (text.empty()) return std::nullopt;
    auto e = parse_endpoint(text, fmt::format("{}: {}.endpoint", src, key));
    if (!e) return std::move(e).error();
    out = std::move(e).value();
    return std::nullopt;
  };
  if (const auto s = root["servo"]) {
    SWARMLOC_CFG(r.only(s, "servo", {"endpoint", "id", "zero_step", "profile_velocity"}));
    SWARMLOC_CFG(endpoint(s, "servo", c.servo_endpoint));
    SWARMLOC_CFG(r.get(s, "servo", "id", c.servo_id));
    SWARMLOC_CFG(r.get(s, "servo", "zero_step", c.zero_step));
    SWARMLOC_CFG(r.get(s, "servo", "profile_velocity", c.servo_profile_velocity));
  }
  if (const auto l = root["lidar"]) {
    SWARMLOC_CFG(r.only(l, "lidar", {"endpoint", "rate_hz", "require_schedule", "model", "power_en"}));
    SWARMLOC_CFG(endpoint(l, "lidar", c.lidar_endpoint));
    SWARMLOC_CFG(r.get(l, "lidar", "rate_hz", c.lidar_rate_hz));
    SWARMLOC_CFG(r.get(l, "lidar", "require_schedule", c.require_schedule));
    if (const auto m = l["model"]) {
      SWARMLOC_CFG(r.only(m, "lidar.model", {"unit", "k", "b", "sigma_cm", "landmark_radius_mm"}));
      if (!m["k"]) return r.error("lidar.model.k", "missing (cm per mm of the fitted model)");
      if (!m["b"]) return r.error("lidar.model.b", "missing (cm offset of the fitted model)");
      SWARMLOC_CFG(r.get(m, "lidar.model", "k", c.lidar_model.k));
      SWARMLOC_CFG(r.get(m, "lidar.model", "b", c.lidar_model.b));
      SWARMLOC_CFG(r.get(m, "lidar.model", "landmark_radius_mm", c.lidar_model.landmark_radius_mm));
      SWARMLOC_CFG(r.table(m["sigma_cm"], "lidar.model.sigma_cm", c.lidar_model.sigma_cm));
    }
    if (const auto g = l["power_en"]) {
      SWARMLOC_CFG(r.only(g, "lidar.power_en", {"chip", "line", "active_low", "start"}));
      if (!g["chip"]) return r.error("lidar.power_en.chip", "missing (gpiochip0, /dev/gpiochip0 or a chip label)");
      if (!g["line"]) return r.error("lidar.power_en.line", "missing (line offset on the chip)");
      GpioLineConfig gl;
      SWARMLOC_CFG(r.get(g, "lidar.power_en", "chip", gl.chip));
      SWARMLOC_CFG(r.get(g, "lidar.power_en", "line", gl.line));
      SWARMLOC_CFG(r.get(g, "lidar.power_en", "active_low", gl.active_low));
      if (gl.chip.empty()) return r.error("lidar.power_en.chip", "must not be empty");
      std::string start = "on";
      SWARMLOC_CFG(r.get(g, "lidar.power_en", "start", start));
      if (start == "on") gl.start = GpioStartLevel::on;
      else if (start == "off") gl.start = GpioStartLevel::off;
      else if (start == "as_is") gl.start = GpioStartLevel::as_is;
      else return r.error("lidar.power_en.start", fmt::format("'{}' unknown (as_is, on, off)", start));
      c.lidar_power_en = gl;
    }
  }
  if (const auto cam = root["camera"]) {
    SWARMLOC_CFG(r.only(cam, "camera", {"endpoint", "width", "height", "exposure_ms", "latency_ms", "hfov_deg",
                                        "centre_column_px", "reopen_after_timeouts"}));
    SWARMLOC_CFG(endpoint(cam, "camera", c.camera_endpoint));
    SWARMLOC_CFG(r.get(cam, "camera", "width", c.camera_width));
    SWARMLOC_CFG(r.get(cam, "camera", "height", c.camera_height));
    SWARMLOC_CFG(r.get(cam, "camera", "exposure_ms", c.exposure_ms));
    SWARMLOC_CFG(r.get(cam, "camera", "reopen_after_timeouts", c.camera_reopen_after_timeouts));
    if (cam["latency_ms"]) {
      double latency_ms = 0;
      SWARMLOC_CFG(r.get(cam, "camera", "latency_ms", latency_ms));
      c.camera_latency_ms = latency_ms;
    }
    double hfov_deg = c.controller.hfov_rad * 180.0 / std::numbers::pi;
    SWARMLOC_CFG(r.get(cam, "camera", "hfov_deg", hfov_deg));
    c.controller.hfov_rad = hfov_deg * std::numbers::pi / 180.0;
    c.controller.centre_column_px = (c.camera_width - 1) / 2.0;
    SWARMLOC_CFG(r.get(cam, "camera", "centre_column_px", c.controller.centre_column_px));
    c.controller.image_width = static_cast<int>(c.camera_width);
  }
  if (const auto d = root["detector"]) {
    SWARMLOC_CFG(r.only(d, "detector", {"rate_hz", "acquire_iterations", "particles", "seed", "detect_spread_px", "min_support"}));
    SWARMLOC_CFG(r.get(d, "detector", "rate_hz", c.detector_rate_hz));
    SWARMLOC_CFG(r.get(d, "detector", "acquire_iterations", c.acquire_iterations));
    SWARMLOC_CFG(r.get(d, "detector", "particles", c.detector.particles));
    SWARMLOC_CFG(r.get(d, "detector", "seed", c.detector.seed));
    SWARMLOC_CFG(r.get(d, "detector", "detect_spread_px", c.detector.detect_spread_px));
    SWARMLOC_CFG(r.get(d, "detector", "min_support", c.detector.min_support));
  }
  if (const auto k = root["controller"]) {
    SWARMLOC_CFG(r.only(k, "controller", {"dwell_ms", "search_step_deg", "predict", "lost_timeout_ms"}));
    double dwell_ms = std::chrono::duration<double, std::milli>(c.controller.dwell).count();
    double lost_ms = std::chrono::duration<double, std::milli>(c.controller.lost_timeout).count();
    double step_deg = c.controller.search_step_rad * 180.0 / std::numbers::pi;
    SWARMLOC_CFG(r.get(k, "controller", "dwell_ms", dwell_ms));
    SWARMLOC_CFG(r.get(k, "controller", "lost_timeout_ms", lost_ms));
    SWARMLOC_CFG(r.get(k, "controller", "search_step_deg", step_deg));
    SWARMLOC_CFG(r.get(k, "controller", "predict", c.controller.predict));
    c.controller.dwell = std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double, std::milli>(dwell_ms));
    c.controller.lost_timeout = std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double, std::milli>(lost_ms));
    c.controller.search_step_rad = step_deg * std::numbers::pi / 180.0;
  }
  SWARMLOC_CFG(r.table(root["angle_sigma_rad"], "angle_sigma_rad", c.angle_sigma_rad));
  if (const auto m = root["measure"]) {
    SWARMLOC_CFG(r.only(m, "measure", {"readings_per_target", "lock_frames", "lock_error_rad", "target_timeout_s"}));
    SWARMLOC_CFG(r.get(m, "measure", "readings_per_target", c.readings_per_target));
    SWARMLOC_CFG(r.get(m, "measure", "lock_frames", c.lock_frames));
    SWARMLOC_CFG(r.get(m, "measure", "lock_error_rad", c.lock_error_rad));
    SWARMLOC_CFG(r.get(m, "measure", "target_timeout_s", c.target_timeout_s));
  }
  if (const auto ts = root["targets"]) {
    if (!ts.IsSequence()) return r.error("targets", "must be a list of {id, upper, lower}");
    for (std::size_t i = 0; i < ts.size(); ++i) {
      const auto key = fmt::format("targets[{}]", i);
      SWARMLOC_CFG(r.only(ts[i], key, {"id", "upper", "lower", "radius_mm"}));
      TargetConfig t;
      if (!ts[i]["id"]) return r.error(key + ".id", "missing");
      SWARMLOC_CFG(r.get(ts[i], key, "id", t.id));
      SWARMLOC_CFG(r.get(ts[i], key, "radius_mm", t.radius_mm));
      YAML::Node colours;
      if (ts[i]["upper"]) colours["upper"] = ts[i]["upper"];
      if (ts[i]["lower"]) colours["lower"] = ts[i]["lower"];
      auto col = vision::landmark_colours_from_yaml(colours);
      if (!col) return r.error(key, col.error().message);
      t.colours = *col;
      t.colours_given = ts[i]["upper"] || ts[i]["lower"];
      c.targets.push_back(std::move(t));
    }
  }
  if (const auto t = root["time"]) {
    SWARMLOC_CFG(r.only(t, "time", {"source", "period_s", "warmup_period_s", "fast_period_s", "stale_after_s", "min_samples",
                                    "max_error_ms"}));
    SWARMLOC_CFG(r.get(t, "time", "source", c.time.source));
    SWARMLOC_CFG(r.get(t, "time", "period_s", c.time.period_s));
    SWARMLOC_CFG(r.get(t, "time", "fast_period_s", c.time.fast_period_s));
    SWARMLOC_CFG(r.get(t, "time", "warmup_period_s", c.time.warmup_period_s));
    SWARMLOC_CFG(r.get(t, "time", "stale_after_s", c.time.stale_after_s));
    SWARMLOC_CFG(r.get(t, "time", "max_error_ms", c.time.max_error_ms));
    int min_samples = static_cast<int>(c.time.fit.min_samples);
    SWARMLOC_CFG(r.get(t, "time", "min_samples", min_samples));
    if (min_samples < 1) return r.error("time.min_samples", "must be >= 1");
    c.time.fit.min_samples = static_cast<std::size_t>(min_samples);
  }
  if (const auto s = root["sim"]) {
    SWARMLOC_CFG(r.only(s, "sim", {"scenario", "seed"}));
    SWARMLOC_CFG(r.get(s, "sim", "scenario", c.sim_scenario));
    SWARMLOC_CFG(r.get(s, "sim", "seed", c.sim_seed));
  }
  c.lidar_model.unit = c.unit;
  SWARMLOC_TRY(c.validate());
  return c;
}

// yaml-cpp throws from as<>() on shapes the checks above do not expect (a mapping or a
// sequence used as a key, "{kind: mqtt, {a: 1}}"); an uncaught one terminated the process
// (found by fuzz/fuzz_unit_config.cpp). Every such exception becomes an error naming the file and line.
hal::Result<UnitConfig> parse_unit_config(std::string_view yaml_text, std::string_view source) {
  try {
    return parse_unit_config_throwing(yaml_text, source);
  } catch (const YAML::Exception& e) {
    const std::string where = e.mark.is_null() ? std::string(source) : fmt::format("{}:{}", source, e.mark.line + 1);
    return hal::make_error(ErrorKind::invalid_argument, fmt::format("{}: {}", where, e.msg));
  }
}

hal::Result<UnitConfig> load_unit_config(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return hal::errno_error(fmt::format("cannot open unit config '{}'", file.string()), errno);
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_unit_config(ss.str(), file.string());
}

}  // namespace swarmloc::runtime
