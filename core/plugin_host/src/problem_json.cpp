#include "swarmloc/plugin_host/problem_json.hpp"

#include <fmt/format.h>
#include <cmath>
#include <initializer_list>
#include <unordered_map>

#include "swarmloc/estimation/validate.hpp"
#include "swarmloc/geometry/angle.hpp"

namespace swarmloc::plugin_host {

using estimation::Problem;
using hal::ErrorKind;
using nlohmann::json;

namespace {

hal::Error bad(const std::string& field, const std::string& what) {
  return hal::make_error(ErrorKind::invalid_argument, fmt::format("{}: {}", field, what));
}

const char* type_name(const json& j) {
  return j.type_name();
}

hal::Status only_keys(const json& obj, const std::string& field,
                      std::initializer_list<std::string_view> allowed) {
  for (const auto& [key, value] : obj.items()) {
    bool ok = false;
    for (auto a : allowed) ok = ok || key == a;
    if (!ok) {
      std::string list;
      for (auto a : allowed) list += fmt::format("{}{}", list.empty() ? "" : ", ", a);
      return bad(field.empty() ? key : field + "." + key,
                 fmt::format("unknown key (expected one of: {})", list));
    }
  }
  return {};
}

// Field names are built only when reporting an error (a 4000-measurement problem has 24000
// fields on the good path).
hal::Result<double> number(const json& obj, const std::string& field, const char* key,
                           std::optional<double> fallback = std::nullopt) {
  auto name = [&] { return field.empty() ? std::string(key) : field + "." + key; };
  auto it = obj.find(key);
  if (it == obj.end()) {
    if (fallback) return *fallback;
    return bad(name(), "missing");
  }
  if (!it->is_number()) return bad(name(), fmt::format("must be a number, got {}", type_name(*it)));
  const double v = it->get<double>();
  if (!std::isfinite(v)) return bad(name(), "must be a finite number");
  return v;
}

hal::Result<std::string> string_field(const json& obj, const std::string& field, const char* key) {
  auto name = [&] { return field + "." + key; };
  auto it = obj.find(key);
  if (it == obj.end()) return bad(name(), "missing");
  if (!it->is_string()) return bad(name(), fmt::format("must be a string, got {}", type_name(*it)));
  auto s = it->get<std::string>();
  if (s.empty()) return bad(name(), "must be a non-empty string");
  return s;
}

hal::Result<Eigen::Matrix3d> cov3(const json& j, const std::string& name) {
  if (!j.is_array() || j.size() != 3) return bad(name, "must be a 3x3 array of numbers");
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    const auto& row = j[static_cast<std::size_t>(r)];
    if (!row.is_array() || row.size() != 3) return bad(name, "must be a 3x3 array of numbers");
    for (int c = 0; c < 3; ++c) {
      const auto& v = row[static_cast<std::size_t>(c)];
      if (!v.is_number()) return bad(fmt::format("{}[{}][{}]", name, r, c), "must be a number");
      m(r, c) = v.get<double>();
      if (!std::isfinite(m(r, c)))
        return bad(fmt::format("{}[{}][{}]", name, r, c), "must be a finite number");
    }
  }
  if (!geometry::is_covariance(m)) return bad(name, "must be symmetric positive semi-definite");
  return m;
}

const json* array_field(const json& root, const char* key, bool required, hal::Error* err) {
  auto it = root.find(key);
  if (it == root.end()) {
    if (required) *err = bad(key, "missing (an array is required)");
    return nullptr;
  }
  if (!it->is_array()) {
    *err = bad(key, fmt::format("must be an array, got {}", type_name(*it)));
    return nullptr;
  }
  return &*it;
}

using NodeIndex =
    std::unordered_map<std::string, std::uint32_t>;  // id → node (units, then landmarks)

hal::Status add_id(NodeIndex& index, const std::string& id, const std::string& field,
                   std::uint32_t node) {
  auto [it, fresh] = index.emplace(id, node);
  if (!fresh) return bad(field + ".id", fmt::format("duplicate id '{}'", id));
  return {};
}

// A unit's {x, y, phi} pose and its optional 3x3 covariance (a known unit).
hal::Result<geometry::PoseGaussian> known_pose(const json& u, const json& pose,
                                               const std::string& field) {
  const std::string pf = field + ".pose";
  if (!pose.is_object()) return bad(pf, fmt::format("must be an object, got {}", type_name(pose)));
  SWARMLOC_TRY(only_keys(pose, pf, {"x", "y", "phi"}));
  auto x = number(pose, pf, "x");
  if (!x) return std::move(x).error();
  auto y = number(pose, pf, "y");
  if (!y) return std::move(y).error();
  auto phi = number(pose, pf, "phi");
  if (!phi) return std::move(phi).error();
  geometry::PoseGaussian g;
  g.mean = {*x, *y, geometry::wrap_angle(*phi)};
  if (auto c = u.find("cov"); c != u.end()) {
    auto m = cov3(*c, field + ".cov");
    if (!m) return std::move(m).error();
    g.cov = *m;
  }
  return g;
}

hal::Result<estimation::UnitSpec> unit_from_json(const json& u, const std::string& field,
                                                 NodeIndex& index, std::uint32_t node) {
  if (!u.is_object()) return bad(field, fmt::format("must be an object, got {}", type_name(u)));
  SWARMLOC_TRY(only_keys(u, field, {"id", "pose", "cov"}));
  auto id = string_field(u, field, "id");
  if (!id) return std::move(id).error();
  SWARMLOC_TRY(add_id(index, *id, field, node));
  estimation::UnitSpec spec{*id, std::nullopt};
  if (auto pose = u.find("pose"); pose != u.end()) {
    auto g = known_pose(u, *pose, field);
    if (!g) return std::move(g).error();
    spec.pose = *g;
  } else if (u.contains("cov")) {
    return bad(field + ".cov", "given without a pose (only a known unit has a covariance)");
  }
  return spec;
}

hal::Result<estimation::LandmarkSpec> landmark_from_json(const json& l, const std::string& field,
                                                         NodeIndex& index, std::uint32_t node) {
  if (!l.is_object()) return bad(field, fmt::format("must be an object, got {}", type_name(l)));
  SWARMLOC_TRY(only_keys(l, field, {"id"}));
  auto id = string_field(l, field, "id");
  if (!id) return std::move(id).error();
  SWARMLOC_TRY(add_id(index, *id, field, node));
  return estimation::LandmarkSpec{*id};
}

// Values no sensor of a unit produces in the contract's units (mm, rad), each with the unit
// mistake that produces them. The bounds: a bearing is wrapped to [−π, π]; the LIDAR-Lite v3
// and the camera range from 10s of cm to 40 m (LIDAR-Lite v3 manual, "Specifications"), so
// 10 mm..100 m holds every real range with a margin; no sensor of the unit is better than
// 0.1 mm in range, and a bearing σ of 1 rad (57°) is the whole field of view.
hal::Status plausible_units(const std::string& field, double rho, double theta, double sr,
                            double st) {
  constexpr double kRad = 180.0 / geometry::kPi;
  if (std::abs(theta) > geometry::kPi + 1e-9)
    return bad(field + ".theta",
               fmt::format("{:g} is outside [-pi, pi]: bearings are in radians; degrees? "
                           "({:g} degrees would be {:.4f} rad)",
                           theta, theta, theta / kRad));
  if (rho > 0.0 && rho < 10.0)
    return bad(field + ".rho",
               fmt::format("{:g} mm is below 10 mm: ranges are in millimetres; metres? ({:g} m "
                           "would be {:g} mm)",
                           rho, rho, rho * 1000.0));
  if (rho > 100000.0)
    return bad(field + ".rho",
               fmt::format("{:g} mm is beyond 100 m: ranges are in millimetres; micrometres? "
                           "({:g} um would be {:g} mm)",
                           rho, rho, rho / 1000.0));
  if (sr > 0.0 && sr < 0.1)
    return bad(field + ".sigma_rho",
               fmt::format("{:g} mm is below 0.1 mm: sigma_rho is in millimetres; metres? "
                           "({:g} m would be {:g} mm)",
                           sr, sr, sr * 1000.0));
  if (sr > 100000.0)
    return bad(field + ".sigma_rho",
               fmt::format("{:g} mm is beyond 100 m: sigma_rho is in millimetres", sr));
  if (st >= 1.0)
    return bad(field + ".sigma_theta",
               fmt::format("{:g} rad is 1 rad or more: sigma_theta is in radians; degrees? "
                           "({:g} degrees would be {:.4g} rad)",
                           st, st, st / kRad));
  return {};
}

hal::Result<estimation::Measurement> measurement_from_json(const json& m, const std::string& field,
                                                           const NodeIndex& index,
                                                           std::size_t unit_count) {
  if (!m.is_object()) return bad(field, fmt::format("must be an object, got {}", type_name(m)));
  SWARMLOC_TRY(
      only_keys(m, field, {"from", "to", "rho", "theta", "sigma_rho", "sigma_theta", "t"}));
  auto from = string_field(m, field, "from");
  if (!from) return std::move(from).error();
  auto to = string_field(m, field, "to");
  if (!to) return std::move(to).error();
  auto f = index.find(*from);
  if (f == index.end()) return bad(field + ".from", fmt::format("unknown unit id '{}'", *from));
  if (f->second >= unit_count)
    return bad(field + ".from", fmt::format("'{}' is a landmark; only units measure", *from));
  auto t = index.find(*to);
  if (t == index.end()) return bad(field + ".to", fmt::format("unknown id '{}'", *to));
  estimation::Measurement meas;
  meas.from = f->second;
  meas.to = t->second;
  auto rho = number(m, field, "rho");
  if (!rho) return std::move(rho).error();
  auto theta = number(m, field, "theta");
  if (!theta) return std::move(theta).error();
  auto sr = number(m, field, "sigma_rho");
  if (!sr) return std::move(sr).error();
  auto st = number(m, field, "sigma_theta");
  if (!st) return std::move(st).error();
  auto time = number(m, field, "t", 0.0);
  if (!time) return std::move(time).error();
  SWARMLOC_TRY(plausible_units(field, *rho, *theta, *sr, *st));
  meas.rho_mm = *rho;
  meas.theta_rad = geometry::wrap_angle(*theta);
  meas.sigma_rho_mm = *sr;
  meas.sigma_theta_rad = *st;
  meas.t_s = *time;
  return meas;
}

}  // namespace

hal::Result<Problem> problem_from_json(const json& root) {
  if (!root.is_object())
    return bad("problem", fmt::format("must be a JSON object, got {}", type_name(root)));
  SWARMLOC_TRY(only_keys(root, "", {"units", "landmarks", "measurements", "t"}));
  Problem p;
  hal::Error err;
  const json* units = array_field(root, "units", true, &err);
  if (!units) return err;
  const json* landmarks = array_field(root, "landmarks", false, &err);
  if (!landmarks && root.contains("landmarks")) return err;
  const json* measurements = array_field(root, "measurements", true, &err);
  if (!measurements) return err;
  {
    SWARMLOC_TRY_ASSIGN(auto t, number(root, "", "t", 0.0));
    p.t_s = t;
  }
  // Before any element is read: a 100 000-unit problem is refused at once, not after parsing.
  SWARMLOC_TRY(estimation::check_size(units->size() + (landmarks ? landmarks->size() : 0),
                                      measurements->size()));
  NodeIndex index;
  p.units.reserve(units->size());
  for (std::size_t i = 0; i < units->size(); ++i) {
    SWARMLOC_TRY_ASSIGN(auto u, unit_from_json((*units)[i], fmt::format("units[{}]", i), index,
                                               static_cast<std::uint32_t>(i)));
    p.units.push_back(std::move(u));
  }
  if (landmarks) {
    p.landmarks.reserve(landmarks->size());
    for (std::size_t i = 0; i < landmarks->size(); ++i) {
      SWARMLOC_TRY_ASSIGN(
          auto l, landmark_from_json((*landmarks)[i], fmt::format("landmarks[{}]", i), index,
                                     static_cast<std::uint32_t>(p.units.size() + i)));
      p.landmarks.push_back(std::move(l));
    }
  }
  p.measurements.reserve(measurements->size());
  for (std::size_t i = 0; i < measurements->size(); ++i) {
    SWARMLOC_TRY_ASSIGN(
        auto m, measurement_from_json((*measurements)[i], fmt::format("measurements[{}]", i), index,
                                      p.units.size()));
    p.measurements.push_back(m);
  }
  SWARMLOC_TRY(estimation::validate(p));
  return p;
}

hal::Result<Problem> parse_problem(std::string_view text) {
  if (text.size() > kMaxProblemBytes)
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("problem: {} bytes, more than the {} MiB a problem may have",
                                       text.size(), kMaxProblemBytes >> 20));
  json j;
  try {
    j = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("problem: not valid JSON ({})", e.what()));
  } catch (const json::out_of_range& e) {
    // A literal such as 1e999 overflows a double: a non-finite number.
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("problem: non-finite number ({})", e.what()));
  }
  return problem_from_json(j);
}

namespace {
json matrix_json(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(std::move(row));
  }
  return rows;
}
}  // namespace

json problem_to_json(const Problem& problem) {
  json units = json::array();
  for (const auto& u : problem.units) {
    json ju{{"id", u.id}};
    if (u.pose) {
      ju["pose"] = {
          {"x", u.pose->mean.x_mm}, {"y", u.pose->mean.y_mm}, {"phi", u.pose->mean.phi_rad}};
      if (!u.pose->cov.isZero(0.0)) ju["cov"] = matrix_json(u.pose->cov);
    }
    units.push_back(std::move(ju));
  }
  json landmarks = json::array();
  for (const auto& l : problem.landmarks) landmarks.push_back({{"id", l.id}});
  json measurements = json::array();
  for (const auto& m : problem.measurements) {
    json jm{{"from", problem.units[m.from].id},
            {"to", problem.node_id(m.to)},
            {"rho", m.rho_mm},
            {"theta", m.theta_rad},
            {"sigma_rho", m.sigma_rho_mm},
            {"sigma_theta", m.sigma_theta_rad}};
    if (m.t_s != 0.0) jm["t"] = m.t_s;
    measurements.push_back(std::move(jm));
  }
  json out{{"units", std::move(units)},
           {"landmarks", std::move(landmarks)},
           {"measurements", std::move(measurements)}};
  if (problem.t_s != 0.0) out["t"] = problem.t_s;
  return out;
}

json solution_to_json(std::string_view estimator_name, const Problem& problem,
                      const estimation::Solution& solution) {
  using estimation::Resolution;
  json units = json::array();
  json landmarks = json::array();
  json unresolved = json::array();
  for (std::size_t i = 0; i < problem.units.size(); ++i) {
    const auto& e = solution.units.at(i);
    const auto& id = problem.units[i].id;
    if (e.resolution == Resolution::full_pose) {
      units.push_back(
          {{"id", id},
           {"pose",
            {{"x", e.pose.mean.x_mm}, {"y", e.pose.mean.y_mm}, {"phi", e.pose.mean.phi_rad}}},
           {"cov", matrix_json(e.pose.cov)}});
    } else if (e.resolution == Resolution::position_only) {
      units.push_back({{"id", id},
                       {"pose", {{"x", e.pose.mean.x_mm}, {"y", e.pose.mean.y_mm}}},
                       {"cov", matrix_json(e.pose.cov.topLeftCorner<2, 2>())}});
    } else {
      unresolved.push_back(id);
    }
  }
  for (std::size_t i = 0; i < problem.landmarks.size(); ++i) {
    const auto& e = solution.landmarks.at(i);
    const auto& id = problem.landmarks[i].id;
    if (e.resolution == Resolution::unresolved) {
      unresolved.push_back(id);
    } else {
      landmarks.push_back({{"id", id},
                           {"position", {{"x", e.position.mean.x()}, {"y", e.position.mean.y()}}},
                           {"cov", matrix_json(e.position.cov)}});
    }
  }
  return {{"estimator", estimator_name},
          {"units", std::move(units)},
          {"landmarks", std::move(landmarks)},
          {"unresolved", std::move(unresolved)}};
}

}  // namespace swarmloc::plugin_host
