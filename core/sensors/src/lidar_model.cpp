#include "swarmloc/sensors/lidar_model.hpp"

#include "yaml_nodes.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>

namespace swarmloc::sensors {

using hal::ErrorKind;
using hal::make_error;

double RangeEstimate::sigma_mm() const { return std::sqrt(variance_mm2); }

hal::Status LidarModel::validate() const {
  const std::string who = "LiDAR model" + (unit.empty() ? std::string() : " '" + unit + "'");
  if (!std::isfinite(k) || k <= 0) return make_error(ErrorKind::invalid_argument, who + ": k must be a positive number");
  if (!std::isfinite(b)) return make_error(ErrorKind::invalid_argument, who + ": b must be finite");
  if (!std::isfinite(landmark_radius_mm) || landmark_radius_mm < 0)
    return make_error(ErrorKind::invalid_argument, who + ": landmark_radius_mm must be >= 0");
  for (const auto& p : sigma_cm.points())
    if (!(p.y > 0)) return make_error(ErrorKind::invalid_argument, who + ": sigma_cm values must be > 0");
  return {};
}

hal::Result<RangeEstimate> LidarModel::estimate(std::span<const double> readings_cm) const {
  if (readings_cm.empty()) return make_error(ErrorKind::invalid_argument, "range estimate: no readings");
  for (double r : readings_cm)
    if (!std::isfinite(r)) return make_error(ErrorKind::invalid_argument, "range estimate: a reading is not finite");
  RangeEstimate e;
  e.n = readings_cm.size();
  e.mean_reading_cm = std::accumulate(readings_cm.begin(), readings_cm.end(), 0.0) / static_cast<double>(e.n);
  e.distance_mm = to_mm(e.mean_reading_cm);  // eq. 3.5: μ_d = (μ − b)/k
  const double s = sigma_reading_cm(e.distance_mm);
  e.variance_mm2 = (s * s) / (k * k * static_cast<double>(e.n));  // σ_d² = σ_dM²/(k² N)
  e.rho_mm = e.distance_mm + landmark_radius_mm;
  return e;
}

std::string to_yaml(const LidarModel& m) {
  YAML::Emitter out;
  out << YAML::Comment("LiDAR range model (thesis 3.4.2.1): d_M[cm] = k * d[mm] + b, sigma_cm by true mm");
  out << YAML::BeginMap;
  out << YAML::Key << "unit" << YAML::Value << m.unit;
  out << YAML::Key << "k" << YAML::Value << YAML::Precision(8) << m.k;
  out << YAML::Key << "b" << YAML::Value << YAML::Precision(8) << m.b;
  out << YAML::Key << "landmark_radius_mm" << YAML::Value << m.landmark_radius_mm;
  out << YAML::Key << "sigma_cm" << YAML::Value << YAML::BeginSeq;
  for (const auto& p : m.sigma_cm.points())
    out << YAML::Flow << YAML::BeginSeq << YAML::Precision(6) << p.x << YAML::Precision(5) << p.y << YAML::EndSeq;
  out << YAML::EndSeq << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

hal::Result<LidarModel> lidar_model_from_node(const YAML::Node& root, const std::string& src,
                                              const std::string& prefix) {
  auto bad = [&](const std::string& key, const std::string& why) {
    return make_error(ErrorKind::invalid_argument, src + ": key '" + prefix + key + "': " + why);
  };
  if (!root.IsMap()) {
    if (prefix.empty()) return make_error(ErrorKind::invalid_argument, src + ": expected a mapping at the top level");
    return bad(prefix.substr(0, prefix.size() - 1), "expected a mapping");
  }
  LidarModel m;
  try {
    if (root["unit"]) m.unit = root["unit"].as<std::string>();
    if (!root["k"]) return bad("k", "missing");
    m.k = root["k"].as<double>();
    if (!root["b"]) return bad("b", "missing");
    m.b = root["b"].as<double>();
    if (root["landmark_radius_mm"]) m.landmark_radius_mm = root["landmark_radius_mm"].as<double>();
    if (!root["sigma_cm"]) return bad("sigma_cm", "missing");
    const YAML::Node s = root["sigma_cm"];
    std::vector<InterpolatedTable::Point> pts;
    if (s.IsScalar()) {
      pts.push_back({0.0, s.as<double>()});
    } else if (s.IsSequence()) {
      for (std::size_t i = 0; i < s.size(); ++i) {
        if (!s[i].IsSequence() || s[i].size() != 2)
          return bad("sigma_cm", "entry " + std::to_string(i) + " must be [distance_mm, sigma_cm]");
        pts.push_back({s[i][0].as<double>(), s[i][1].as<double>()});
      }
    } else {
      return bad("sigma_cm", "must be a number or a list of [distance_mm, sigma_cm]");
    }
    const std::string where = src + ": key '" + prefix + "sigma_cm'";
    SWARMLOC_TRY_ASSIGN(m.sigma_cm, InterpolatedTable::create(std::move(pts), where));
  } catch (const YAML::Exception& e) {
    return make_error(ErrorKind::invalid_argument, src + ": " + (prefix.empty() ? "" : "key '" + prefix + "': ") + e.what());
  }
  if (auto v = m.validate(); !v) return std::move(v).error().with_context(src);
  return m;
}

hal::Result<LidarModel> lidar_model_from_yaml(const std::string& text, std::string_view source) {
  const std::string src(source);
  SWARMLOC_TRY_ASSIGN(const YAML::Node root, parse_yaml(text, src));
  return lidar_model_from_node(root, src, "");
}

hal::Result<LidarModel> load_lidar_model(const std::filesystem::path& path) {
  SWARMLOC_TRY_ASSIGN(const auto text, read_text_file(path, "LiDAR model"));
  return lidar_model_from_yaml(text, path.string());
}

hal::Status save_lidar_model(const LidarModel& m, const std::filesystem::path& path) {
  std::ofstream out(path);
  if (!out) return hal::errno_error("cannot write LiDAR model '" + path.string() + "'", errno);
  out << to_yaml(m);
  if (!out) return hal::errno_error("writing LiDAR model '" + path.string() + "'", errno);
  return {};
}

}  // namespace swarmloc::sensors
