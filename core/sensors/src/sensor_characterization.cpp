#include "swarmloc/sensors/sensor_characterization.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>

#include "thesis_sensors.hpp"
#include "yaml_nodes.hpp"

namespace swarmloc::sensors {

using hal::ErrorKind;
using hal::make_error;

namespace {

hal::Error bad(const std::string& src, const std::string& key, const std::string& why) {
  return make_error(ErrorKind::invalid_argument, src + ": key '" + key + "': " + why);
}

// A number in [lo, hi] under `parent[name]`, `fallback` when absent.
hal::Result<double> bounded(const YAML::Node& parent, const std::string& name,
                            const std::string& src, const std::string& key, double lo, double hi,
                            double fallback) {
  const YAML::Node n = parent[name];
  if (!n) return fallback;
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    return bad(src, key, "must be a number");
  }
  if (!std::isfinite(v) || v < lo || v > hi)
    return bad(src, key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

}  // namespace

hal::Result<SensorCharacterization> characterization_from_yaml(const std::string& text,
                                                               std::string_view source) {
  const std::string src(source);
  SWARMLOC_TRY_ASSIGN(const YAML::Node root, parse_yaml(text, src));
  if (!root.IsMap())
    return make_error(ErrorKind::invalid_argument, src + ": expected a mapping at the top level");
  for (const auto& kv : root) {
    const auto key = kv.first.as<std::string>();
    if (key != "unit" && key != "lidar" && key != "angle" && key != "servo")
      return bad(src, key, "unknown (known: unit, lidar, angle, servo)");
  }
  SensorCharacterization c;
  if (!root["unit"] || !root["unit"].IsScalar())
    return bad(src, "unit", "missing (a name such as S1)");
  c.unit = root["unit"].Scalar();
  if (!root["lidar"]) return bad(src, "lidar", "missing");
  SWARMLOC_TRY_ASSIGN(c.lidar, lidar_model_from_node(root["lidar"], src, "lidar."));
  c.lidar.unit = c.unit;
  SWARMLOC_TRY_ASSIGN(
      c.weak_return_rate,
      bounded(root["lidar"], "weak_return_rate", src, "lidar.weak_return_rate", 0.0, 1.0, 0.0));
  if (!root["angle"]) return bad(src, "angle", "missing");
  SWARMLOC_TRY_ASSIGN(c.angle, angular_sigma_from_node(root["angle"], src, "angle."));
  c.angle.unit = c.unit;
  if (!root["servo"] || !root["servo"].IsMap())
    return bad(src, "servo", "missing (a mapping {zero_step})");
  if (!root["servo"]["zero_step"]) return bad(src, "servo.zero_step", "missing");
  SWARMLOC_TRY_ASSIGN(const double zero, bounded(root["servo"], "zero_step", src, "servo.zero_step",
                                                 0.0, 4095.0, 2048.0));
  if (zero != std::floor(zero))
    return bad(src, "servo.zero_step", "must be a whole encoder step");
  c.servo_zero_step = static_cast<int>(zero);
  return c;
}

hal::Result<SensorCharacterization> load_characterization(const std::filesystem::path& path) {
  SWARMLOC_TRY_ASSIGN(const auto text, read_text_file(path, "sensor characterization"));
  return characterization_from_yaml(text, path.string());
}

hal::Result<SensorCharacterization> thesis_characterization(std::string_view unit) {
  if (unit.starts_with("thesis-")) unit.remove_prefix(7);
  for (const auto& f : detail::kThesisSensorFiles)
    if (f.unit == unit) return characterization_from_yaml(std::string(f.yaml), f.path);
  return make_error(ErrorKind::not_found,
                    "thesis sensor unit '" + std::string(unit) + "' unknown (known: S1, S2)");
}

std::vector<std::string> thesis_units() {
  std::vector<std::string> out;
  for (const auto& f : detail::kThesisSensorFiles) out.emplace_back(f.unit);
  return out;
}

}  // namespace swarmloc::sensors
