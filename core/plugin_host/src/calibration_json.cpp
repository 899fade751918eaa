#include "swarmloc/plugin_host/calibration_json.hpp"

#include <fmt/format.h>
#include <cmath>

namespace swarmloc::plugin_host {

using hal::ErrorKind;
using nlohmann::json;

namespace {

hal::Error bad(const std::string& field, const std::string& what) {
  return hal::make_error(ErrorKind::invalid_argument, fmt::format("{}: {}", field, what));
}

hal::Result<double> num(const json& obj, const std::string& prefix, const char* key,
                        std::optional<double> fallback = std::nullopt,
                        const char* missing_note = "") {
  const std::string name = prefix.empty() ? key : prefix + "." + key;
  auto it = obj.find(key);
  if (it == obj.end()) {
    if (fallback) return *fallback;
    return bad(name, std::string("missing") + missing_note);
  }
  if (!it->is_number()) return bad(name, fmt::format("must be a number, got {}", it->type_name()));
  const double v = it->get<double>();
  if (!std::isfinite(v)) return bad(name, "must be a finite number");
  return v;
}

hal::Status only(const json& obj, const std::string& prefix,
                 std::initializer_list<std::string_view> keys) {
  for (const auto& [k, v] : obj.items()) {
    bool ok = false;
    for (auto a : keys) ok = ok || a == k;
    if (!ok) return bad(prefix.empty() ? k : prefix + "." + k, "unknown key");
  }
  return {};
}

#define SWL_NUM(var, ...) SWARMLOC_TRY_ASSIGN(const double var, num(__VA_ARGS__))

}  // namespace

hal::Result<CalibrationInput> parse_calibration_input(std::string_view text) {
  json root;
  try {
    root = json::parse(text.begin(), text.end());
  } catch (const json::exception& e) {
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("calibration input: not valid JSON ({})", e.what()));
  }
  if (!root.is_object()) return bad("calibration input", "must be a JSON object");
  SWARMLOC_TRY(only(root, "", {"initial", "sigma_rho", "sigma_theta", "max_iterations", "points"}));
  CalibrationInput in;
  auto init = root.find("initial");
  if (init == root.end()) return bad("initial", "missing (the initial guess {x, y, phi})");
  if (!init->is_object()) return bad("initial", "must be an object {x, y, phi}");
  SWARMLOC_TRY(only(*init, "initial", {"x", "y", "phi"}));
  {
    SWL_NUM(x, *init, "initial", "x");
    SWL_NUM(y, *init, "initial", "y");
    SWL_NUM(phi, *init, "initial", "phi");
    in.initial = {x, y, phi};
  }
  std::optional<double> def_sr;
  std::optional<double> def_st;
  if (root.contains("sigma_rho")) {
    SWL_NUM(v, root, "", "sigma_rho");
    if (v <= 0) return bad("sigma_rho", fmt::format("must be > 0, got {}", v));
    def_sr = v;
  }
  if (root.contains("sigma_theta")) {
    SWL_NUM(v, root, "", "sigma_theta");
    if (v <= 0) return bad("sigma_theta", fmt::format("must be > 0, got {}", v));
    def_st = v;
  }
  if (auto it = root.find("max_iterations"); it != root.end()) {
    if (!it->is_number_integer() || it->get<long long>() < 1 || it->get<long long>() > 100000)
      return bad("max_iterations", "must be an integer in 1..100000");
    in.options.max_iterations = static_cast<int>(it->get<long long>());
  }
  auto pts = root.find("points");
  if (pts == root.end()) return bad("points", "missing (an array is required)");
  if (!pts->is_array()) return bad("points", "must be an array");
  for (std::size_t i = 0; i < pts->size(); ++i) {
    const json& p = (*pts)[i];
    const std::string f = fmt::format("points[{}]", i);
    if (!p.is_object()) return bad(f, "must be an object");
    SWARMLOC_TRY(only(p, f, {"landmark", "rho", "theta", "sigma_rho", "sigma_theta"}));
    auto lm = p.find("landmark");
    if (lm == p.end()) return bad(f + ".landmark", "missing");
    if (!lm->is_object()) return bad(f + ".landmark", "must be an object {x, y}");
    SWARMLOC_TRY(only(*lm, f + ".landmark", {"x", "y"}));
    SWL_NUM(lx, *lm, f + ".landmark", "x");
    SWL_NUM(ly, *lm, f + ".landmark", "y");
    SWL_NUM(rho, p, f, "rho");
    SWL_NUM(theta, p, f, "theta");
    SWL_NUM(sr, p, f, "sigma_rho", def_sr, " (and no top-level default)");
    SWL_NUM(st, p, f, "sigma_theta", def_st, " (and no top-level default)");
    if (rho <= 0) return bad(f + ".rho", fmt::format("must be > 0, got {}", rho));
    if (sr <= 0) return bad(f + ".sigma_rho", fmt::format("must be > 0, got {}", sr));
    if (st <= 0) return bad(f + ".sigma_theta", fmt::format("must be > 0, got {}", st));
    // θ as given, not wrapped: the solver wraps its residuals, and an unwrapped θ in degrees
    // can still be recognised as such by the χ² test (test_calibration_fit).
    in.points.push_back({{lx, ly}, {rho, theta, sr, st}});
  }
  return in;
}

json calibration_result_to_json(const estimation::CalibrationResult& r) {
  json cov = json::array();
  for (int i = 0; i < 3; ++i) cov.push_back({r.pose.cov(i, 0), r.pose.cov(i, 1), r.pose.cov(i, 2)});
  json res = json::array();
  for (const auto& e : r.residuals) res.push_back({{"rho", e.rho_mm}, {"theta", e.theta_rad}});
  return {
      {"pose", {{"x", r.pose.mean.x_mm}, {"y", r.pose.mean.y_mm}, {"phi", r.pose.mean.phi_rad}}},
      {"cov", cov},
      {"sigma",
       {{"x", std::sqrt(r.pose.cov(0, 0))},
        {"y", std::sqrt(r.pose.cov(1, 1))},
        {"phi", std::sqrt(r.pose.cov(2, 2))}}},
      {"iterations", r.iterations},
      {"cost", r.cost},
      {"dof", static_cast<long long>(2 * r.residuals.size()) - 3},
      {"residuals", res}};
}

json calibration_fit_to_json(const estimation::CalibrationFit& fit, double significance) {
  json j{{"cost", fit.cost},
         {"dof", fit.dof},
         {"p_value", fit.p_value},
         {"significance", significance},
         {"cost_rho", fit.cost_rho},
         {"cost_theta", fit.cost_theta},
         {"consistent", fit.consistent}};
  if (!fit.likely_cause.empty()) j["likely_cause"] = fit.likely_cause;
  return j;
}

}  // namespace swarmloc::plugin_host
