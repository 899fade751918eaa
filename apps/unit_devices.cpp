#include "unit_devices.hpp"

#include <fmt/format.h>

#include <cmath>

#include "cli.hpp"
#include "swarmloc/runtime/hardware.hpp"

namespace swarmloc::app {

runtime::UnitConfig load_unit_or_exit(std::string_view command, const std::string& path,
                                      bool json) {
  auto cfg = runtime::load_unit_config(path);
  if (!cfg) {
    print_error(json, command, cfg.error());
    exit_with(kExitUsage);
  }
  return std::move(cfg).value();
}

bool given(const CLI::App& app, std::string_view name) {
  const CLI::Option* opt = app.get_option_no_throw(std::string(name));
  return opt && opt->count() > 0;
}

std::string config_default(std::string_view key) {
  return fmt::format("; default with --config: {}", key);
}

hal::Result<ServoSettings> servo_settings(const runtime::UnitConfig& c) {
  ServoSettings s;
  s.id = c.servo_id;
  s.zero_step = c.zero_step;
  const runtime::Endpoint& e = c.servo_endpoint;
  const std::string what = c.source.string() + ": servo.endpoint";
  if (e.scheme == runtime::EndpointScheme::sim) {
    s.port = fmt::format("sim:{}", c.servo_id);
    return s;
  }
  if (e.scheme != runtime::EndpointScheme::serial)
    return hal::make_error(
        hal::ErrorKind::invalid_argument,
        fmt::format("{}: '{}': the XL430 is on a serial port (serial:/dev/...?baud=1000000)", what,
                    e.str()));
  SWARMLOC_TRY_ASSIGN(const auto serial, runtime::serial_settings(e, what));
  s.port = e.path;
  s.baud = serial.baud;
  s.latency_ms = serial.ftdi_latency_ms;
  return s;
}

hal::Result<LidarSettings> lidar_settings(const runtime::UnitConfig& c) {
  LidarSettings s;
  const runtime::Endpoint& e = c.lidar_endpoint;
  using enum runtime::EndpointScheme;
  if (e.scheme == mcp2221)
    s.mcp2221 = e.path;
  else if (e.scheme == sim)
    s.sim = true;
  else if (e.scheme == i2c)
    s.bus = e.path;
  else
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           fmt::format("{}: lidar.endpoint: '{}': the LIDAR-Lite is on an I2C bus "
                                       "(i2c:/dev/i2c-N, mcp2221:[serial] or sim:)",
                                       c.source.string(), e.str()));
  s.address = c.lidar_address;
  s.power_en = c.lidar_power_en;
  return s;
}

CameraSettings camera_settings(const runtime::UnitConfig& c) {
  CameraSettings s;
  const runtime::Endpoint& e = c.camera_endpoint;
  s.device = e.scheme == runtime::EndpointScheme::v4l2 ? e.path : e.str();
  s.width = c.camera_width;
  s.height = c.camera_height;
  s.exposure_100us = static_cast<std::int32_t>(std::lround(c.exposure_ms * 10.0));
  return s;
}

hal::Result<ToolLandmark> landmark_to_look_for(const runtime::UnitConfig& c,
                                               std::string_view target) {
  const std::string src = c.source.string();
  if (target.empty() && c.landmark) return ToolLandmark{*c.landmark, "landmark:"};
  std::string ids;
  for (std::size_t i = 0; i < c.targets.size(); ++i) {
    const auto& t = c.targets[i];
    ids += (ids.empty() ? "" : ", ") + t.id;
    if (!target.empty() && t.id != target) continue;
    if (!t.colours_given)
      return hal::make_error(
          hal::ErrorKind::invalid_argument,
          fmt::format("{}: targets[{}] ({}): no upper/lower colours to look for (a sim: unit takes "
                      "them from its world): give them, or a landmark: section, or --upper-hue "
                      "and --lower-hue",
                      src, i, t.id));
    return ToolLandmark{t.colours, "target " + t.id};
  }
  return hal::make_error(
      hal::ErrorKind::invalid_argument,
      fmt::format("{}: targets: no target '{}' (the config has {})", src, target, ids));
}

std::string describe(const vision::HsvRange& r) {
  return fmt::format("hue [{}, {}], saturation [{}, {}], value [{}, {}]", r.h_min, r.h_max, r.s_min,
                     r.s_max, r.v_min, r.v_max);
}

}  // namespace swarmloc::app
