#include "swarmloc/sensing/sensor_characterization.hpp"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>

#include "model_sections.hpp"
#include "thesis_sensors.hpp"

namespace swarmloc::sensing {

using hal::ErrorKind;
using hal::make_error;

namespace {

SensorCharacterization read_characterization(const config::Reader& r, const YAML::Node& root) {
  const config::Section doc(r, root, "", {"unit", "lidar", "angle", "servo"});
  SensorCharacterization c;
  c.unit = doc.text("unit", "a name such as S1");
  doc.require("lidar");
  const auto lidar = doc.section(
      "lidar", {"unit", "k", "b", "landmark_radius_mm", "sigma_cm", "weak_return_rate"});
  c.lidar = read_lidar_model(lidar);
  c.lidar.unit = c.unit;
  lidar.get("weak_return_rate", c.weak_return_rate, config::Range::closed(0, 1));
  doc.require("angle");
  c.angle = read_angular_sigma(doc.section("angle", {"unit", "sigma_rad"}));
  c.angle.unit = c.unit;
  doc.require("servo", "a map {zero_step}");
  const auto servo = doc.section("servo", {"zero_step"});
  const double zero = servo.number("zero_step", config::Range::closed(0, 4095));
  if (zero != std::floor(zero)) servo.fail("zero_step", "must be a whole encoder step");
  c.servo_zero_step = static_cast<int>(zero);
  return c;
}

}  // namespace

hal::Result<SensorCharacterization> characterization_from_yaml(const std::string& text,
                                                               std::string_view source) {
  return config::parse_document<SensorCharacterization>(text, std::string(source),
                                                        read_characterization);
}

hal::Result<SensorCharacterization> load_characterization(const std::filesystem::path& path) {
  const auto text = config::read_text_file(path);
  if (!text)
    return text.error().with_context("cannot open sensor characterization '" + path.string() + "'");
  return characterization_from_yaml(*text, path.string());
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

}  // namespace swarmloc::sensing
