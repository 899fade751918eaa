#include "swarmloc/sensing/lidar_model.hpp"

#include "model_sections.hpp"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>

namespace swarmloc::sensing {

using hal::ErrorKind;
using hal::make_error;

double RangeEstimate::sigma_mm() const {
  return std::sqrt(variance_mm2);
}

hal::Status LidarModel::validate() const {
  const std::string who = "LiDAR model" + (unit.empty() ? std::string() : " '" + unit + "'");
  if (!std::isfinite(k) || k <= 0)
    return make_error(ErrorKind::invalid_argument, who + ": k must be a positive number");
  if (!std::isfinite(b)) return make_error(ErrorKind::invalid_argument, who + ": b must be finite");
  if (!std::isfinite(landmark_radius_mm) || landmark_radius_mm < 0)
    return make_error(ErrorKind::invalid_argument, who + ": landmark_radius_mm must be >= 0");
  for (const auto& p : sigma_cm.points())
    if (!(p.y > 0))
      return make_error(ErrorKind::invalid_argument, who + ": sigma_cm values must be > 0");
  return {};
}

hal::Result<RangeEstimate> LidarModel::estimate(std::span<const double> readings_cm) const {
  if (readings_cm.empty())
    return make_error(ErrorKind::invalid_argument, "range estimate: no readings");
  for (double r : readings_cm)
    if (!std::isfinite(r))
      return make_error(ErrorKind::invalid_argument, "range estimate: a reading is not finite");
  RangeEstimate e;
  e.n = readings_cm.size();
  e.mean_reading_cm =
      std::accumulate(readings_cm.begin(), readings_cm.end(), 0.0) / static_cast<double>(e.n);
  e.distance_mm = to_mm(e.mean_reading_cm);  // eq. 3.5: μ_d = (μ − b)/k
  const double s = sigma_reading_cm(e.distance_mm);
  e.variance_mm2 = (s * s) / (k * k * static_cast<double>(e.n));  // σ_d² = σ_dM²/(k² N)
  e.rho_mm = e.distance_mm + landmark_radius_mm;
  return e;
}

std::string to_yaml(const LidarModel& m) {
  YAML::Emitter out;
  out << YAML::Comment(
      "LiDAR range model (thesis 3.4.2.1): d_M[cm] = k * d[mm] + b, sigma_cm by true mm");
  out << YAML::BeginMap;
  out << YAML::Key << "unit" << YAML::Value << m.unit;
  out << YAML::Key << "k" << YAML::Value << YAML::Precision(8) << m.k;
  out << YAML::Key << "b" << YAML::Value << YAML::Precision(8) << m.b;
  out << YAML::Key << "landmark_radius_mm" << YAML::Value << m.landmark_radius_mm;
  out << YAML::Key << "sigma_cm" << YAML::Value << YAML::BeginSeq;
  for (const auto& p : m.sigma_cm.points())
    out << YAML::Flow << YAML::BeginSeq << YAML::Precision(6) << p.x << YAML::Precision(5) << p.y
        << YAML::EndSeq;
  out << YAML::EndSeq << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

LidarModel read_lidar_model(const config::Section& s) {
  LidarModel m;
  s.get("unit", m.unit);
  m.k = s.number("k", config::Range::above(0));
  m.b = s.number("b");
  s.get("landmark_radius_mm", m.landmark_radius_mm, config::Range::at_least(0));
  s.require("sigma_cm");
  // One number is a σ_dM constant over the whole range.
  if (const YAML::Node one = s.at("sigma_cm"); one.IsScalar())
    m.sigma_cm =
        InterpolatedTable(s.reader().number(one, s.path("sigma_cm"), config::Range::above(0)));
  else
    m.sigma_cm = read_table(s, "sigma_cm", "[distance_mm, sigma_cm]");
  if (auto v = m.validate(); !v) s.reader().fail(s.node(), s.path(), v.error().message);
  return m;
}

hal::Result<LidarModel> lidar_model_from_yaml(const std::string& text, std::string_view source) {
  return config::parse_document<LidarModel>(
      text, std::string(source), [](const config::Reader& r, const YAML::Node& root) {
        return read_lidar_model(
            config::Section(r, root, "", {"unit", "k", "b", "landmark_radius_mm", "sigma_cm"}));
      });
}

hal::Result<LidarModel> load_lidar_model(const std::filesystem::path& path) {
  const auto text = config::read_text_file(path);
  if (!text) return text.error().with_context("cannot open LiDAR model '" + path.string() + "'");
  return lidar_model_from_yaml(*text, path.string());
}

hal::Status save_lidar_model(const LidarModel& m, const std::filesystem::path& path) {
  std::ofstream out(path);
  if (!out) return hal::errno_error("cannot write LiDAR model '" + path.string() + "'", errno);
  out << to_yaml(m);
  if (!out) return hal::errno_error("writing LiDAR model '" + path.string() + "'", errno);
  return {};
}

}  // namespace swarmloc::sensing
