#include "swarmloc/sensors/lidar_model.hpp"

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

namespace {

LidarModel make(std::string unit, double k, double b, std::vector<InterpolatedTable::Point> sigma) {
  LidarModel m;
  m.unit = std::move(unit);
  m.k = k;
  m.b = b;
  m.sigma_cm = InterpolatedTable::create(std::move(sigma), "sigma_cm").value();
  return m;
}

}  // namespace

LidarModel LidarModel::thesis_sensor1() {
  return make("S1", 0.1007, 2.6578,
              {{404.8, 7.5}, {709.6, 3.0}, {1014.4, 1.3}, {2033.0, 1.7}, {3052.0, 2.1}, {4062.4, 3.0},
               {5080.0, 2.6}, {6196.0, 4.2}, {7214.0, 3.6}, {8634.4, 5.5}, {10158.4, 5.0}});
}

LidarModel LidarModel::thesis_sensor2() {
  return make("S2", 0.1004, -1.1067,
              {{404.8, 6.5}, {709.6, 2.4}, {1014.4, 1.0}, {2033.0, 1.3}, {3052.0, 1.7}, {4062.4, 2.5},
               {5080.0, 2.1}, {6196.0, 3.4}, {7214.0, 2.9}, {8634.4, 4.5}, {10158.4, 4.1}});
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

hal::Result<LidarModel> lidar_model_from_yaml(const std::string& text, std::string_view source) {
  const std::string src(source);
  auto bad = [&](const std::string& key, const std::string& why) {
    return make_error(ErrorKind::invalid_argument, src + ": key '" + key + "': " + why);
  };
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return make_error(ErrorKind::invalid_argument, src + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) return make_error(ErrorKind::invalid_argument, src + ": expected a mapping at the top level");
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
    auto t = InterpolatedTable::create(std::move(pts), src + ": key 'sigma_cm'");
    if (!t) return std::move(t).error();
    m.sigma_cm = std::move(*t);
  } catch (const YAML::Exception& e) {
    return make_error(ErrorKind::invalid_argument, src + ": " + e.what());
  }
  if (auto v = m.validate(); !v) {
    hal::Error e = std::move(v).error();
    e.message = src + ": " + e.message;
    return e;
  }
  return m;
}

hal::Result<LidarModel> load_lidar_model(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return hal::errno_error("cannot open LiDAR model '" + path.string() + "'", errno);
  std::stringstream ss;
  ss << in.rdbuf();
  return lidar_model_from_yaml(ss.str(), path.string());
}

hal::Status save_lidar_model(const LidarModel& m, const std::filesystem::path& path) {
  std::ofstream out(path);
  if (!out) return hal::errno_error("cannot write LiDAR model '" + path.string() + "'", errno);
  out << to_yaml(m);
  if (!out) return hal::errno_error("writing LiDAR model '" + path.string() + "'", errno);
  return {};
}

}  // namespace swarmloc::sensors
