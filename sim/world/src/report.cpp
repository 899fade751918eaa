#include "swarmloc/sim/report.hpp"

#include "report_figures.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "swarmloc/jsonfmt/jsonfmt.hpp"

namespace swarmloc::sim {

using geometry::distance;
using geometry::Pose2;
using geometry::wrap_angle;

namespace {

using hal::ErrorKind;

hal::Status write_file(const std::filesystem::path& p, const std::string& text,
                       std::vector<std::filesystem::path>& out) {
  std::ofstream f(p);
  f << text;
  if (!f) return hal::errno_error(fmt::format("report: writing {}", p.string()), errno);
  out.push_back(p);
  return {};
}

std::string csv_escape(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string r = "\"";
  for (char ch : s) r += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return r + "\"";
}

}  // namespace

std::vector<GroupRmse> group_rmse(const std::vector<EstimateRecord>& estimates) {
  struct Acc {
    double sum2 = 0, range = 0;
    std::size_t n = 0;
  };
  std::map<std::tuple<std::string, std::string, std::string>, Acc> acc;
  for (const auto& e : estimates) {
    auto& a = acc[{e.trial, e.group, e.estimator}];
    const double err = geometry::distance(e.estimate, e.truth);  // eq. 5.1
    a.sum2 += err * err;
    a.range += e.range_mm;
    ++a.n;
  }
  std::vector<GroupRmse> out;
  for (const auto& [k, a] : acc)
    out.push_back({std::get<0>(k), std::get<1>(k), std::get<2>(k), a.range / a.n,
                   std::sqrt(a.sum2 / a.n), a.n});
  return out;
}

std::optional<double> median_rmse_pct(const std::vector<GroupRmse>& rmse,
                                      const std::string& estimator, double max_range_mm) {
  std::vector<double> v;
  for (const auto& g : rmse)
    if (g.estimator == estimator && g.range_mm > 0 && g.range_mm <= max_range_mm)
      v.push_back(g.pct());
  if (v.empty()) return std::nullopt;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

InterCalibrationRow inter_calibration_row(const std::string& trial, const std::vector<Pose2>& est,
                                          Pose2 truth, double distance_mm) {
  InterCalibrationRow r;
  r.trial = trial;
  r.n = static_cast<int>(est.size());
  r.distance_mm = distance_mm;
  if (est.empty()) return r;
  double su = 0, sv = 0, ss = 0, sc = 0, se2 = 0, sphi2 = 0;
  for (const auto& p : est) {
    su += p.x_mm;
    sv += p.y_mm;
    ss += std::sin(p.phi_rad);
    sc += std::cos(p.phi_rad);
    se2 += std::pow(distance(p.position(), truth.position()), 2);
    sphi2 += std::pow(wrap_angle(p.phi_rad - truth.phi_rad), 2);
  }
  const double n = static_cast<double>(est.size());
  r.u_mean = su / n;
  r.v_mean = sv / n;
  r.u_err = r.u_mean - truth.x_mm;  // eq. 5.3 on the average
  r.v_err = r.v_mean - truth.y_mm;
  r.phi_mean = std::atan2(ss, sc);  // circular mean: never average angles across ±π
  r.phi_err = wrap_angle(r.phi_mean - truth.phi_rad);
  double var = 0;
  for (const auto& p : est) var += std::pow(wrap_angle(p.phi_rad - r.phi_mean), 2);
  r.phi_sigma = est.size() > 1 ? std::sqrt(var / (n - 1)) : 0.0;
  r.position_rmse_mm = std::sqrt(se2 / n);  // eq. 5.4
  r.phi_rmse = std::sqrt(sphi2 / n);
  return r;
}

std::string inter_calibration_table(const std::vector<InterCalibrationRow>& rows) {
  std::string s = fmt::format(
      "{:<10} {:>5} | {:>9} {:>8} | {:>9} {:>8} | {:>16} | {:>8} {:>8} {:>7} {:>7}\n", "Trial", "N",
      "u mu", "u eps", "v mu", "v eps", "Pos. RMSE (mm)", "phi mu", "phi eps", "sigma", "RMSE");
  s += std::string(s.size() - 1, '-') + "\n";
  for (const auto& r : rows) {
    const std::string rmse =
        fmt::format("{:.1f}({:.1f}%)", r.position_rmse_mm,
                    r.distance_mm > 0 ? 100 * r.position_rmse_mm / r.distance_mm : 0.0);
    s += fmt::format(
        "{:<10} {:>5} | {:>9.1f} {:>8.1f} | {:>9.1f} {:>8.1f} | {:>16} | {:>8.4f} {:>8.4f} "
        "{:>7.4f} {:>7.4f}\n",
        r.trial, r.n, r.u_mean, r.u_err, r.v_mean, r.v_err, rmse, r.phi_mean, r.phi_err,
        r.phi_sigma, r.phi_rmse);
  }
  return s;
}

void Report::set_metrics(const nlohmann::json& object) {
  for (const auto& [k, v] : object.items()) metrics_[k] = v;
}

namespace {

// Replaces every non-finite number under `j` by null, naming it under its dotted path.
void null_non_finite(nlohmann::json& j, const std::string& path, nlohmann::json& named) {
  if (j.is_number_float()) {
    const double v = j.get<double>();
    if (std::isfinite(v)) return;
    named[path] = std::isnan(v) ? "nan" : v > 0 ? "inf" : "-inf";
    j = nullptr;
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      null_non_finite(it.value(), path.empty() ? it.key() : path + "." + it.key(), named);
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i)
      null_non_finite(j[i], fmt::format("{}.{}", path, i), named);
  }
}

std::string measurements_csv(const std::vector<MeasurementRecord>& measurements) {
  std::string csv =
      "trial,from,to,t,rho,theta,sigma_rho,sigma_theta,true_rho,true_theta,error_rho,error_theta\n";
  for (const auto& m : measurements)
    csv += fmt::format("{},{},{},{:.4f},{:.2f},{:.5f},{:.3f},{:.5f},{:.2f},{:.5f},{:.2f},{:.5f}\n",
                       csv_escape(m.trial), csv_escape(m.from), csv_escape(m.to), m.t, m.rho,
                       m.theta, m.sigma_rho, m.sigma_theta, m.true_rho, m.true_theta,
                       m.rho - m.true_rho, wrap_angle(m.theta - m.true_theta));
  return csv;
}

}  // namespace

std::string estimates_csv(const std::vector<EstimateRecord>& estimates) {
  std::string csv =
      "trial,group,estimator,target,t,true_x,true_y,est_x,est_y,true_phi,est_phi,cov_xx,cov_xy,cov_"
      "yy,range_mm,"
      "error_mm\n";
  for (const auto& e : estimates)
    csv += fmt::format(
        "{},{},{},{},{:.4f},{:.2f},{:.2f},{:.2f},{:.2f},{},{},{:.4g},{:.4g},{:.4g},{:.1f},{:.2f}\n",
        csv_escape(e.trial), csv_escape(e.group), csv_escape(e.estimator), csv_escape(e.target),
        e.t, e.truth.x(), e.truth.y(), e.estimate.x(), e.estimate.y(),
        e.truth_phi ? fmt::format("{:.5f}", *e.truth_phi) : "",
        e.estimate_phi ? fmt::format("{:.5f}", *e.estimate_phi) : "", e.cov[0], e.cov[1], e.cov[3],
        e.range_mm, geometry::distance(e.estimate, e.truth));
  return csv;
}

std::string Report::metrics_json() const {
  nlohmann::json m = metrics_;
  nlohmann::json non_finite = nlohmann::json::object();
  null_non_finite(m, "", non_finite);
  nlohmann::json j{{"schema_version", kReportSchemaVersion}, {"scenario", scenario_}};
  if (!provenance_.is_null()) j["provenance"] = provenance_;
  j["metrics"] = std::move(m);
  if (!non_finite.empty()) j["non_finite"] = std::move(non_finite);
  return jsonfmt::dump(std::move(j), 2);
}

hal::Result<std::vector<std::filesystem::path>> Report::write(
    const std::filesystem::path& dir) const {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    return hal::make_error(ErrorKind::io,
                           fmt::format("report: cannot create {}: {}", dir.string(), ec.message()));
  std::vector<std::filesystem::path> out;
  SWARMLOC_TRY(write_file(dir / "report.json", metrics_json() + "\n", out));
  SWARMLOC_TRY(write_file(dir / "estimates.csv", estimates_csv(estimates_), out));
  SWARMLOC_TRY(write_file(dir / "measurements.csv", measurements_csv(measurements_), out));

  SWARMLOC_TRY(
      write_figures({scenario_, estimates_, measurements_, markers_, table_, paths_}, dir, out));
  if (!table_.empty())
    SWARMLOC_TRY(write_file(dir / "inter_calibration.txt", inter_calibration_table(table_), out));
  return out;
}

}  // namespace swarmloc::sim
