#include "swarmloc/sim/report.hpp"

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

const char* colour_of(const std::string& estimator, std::size_t index) {
  static constexpr const char* kPalette[] = {"#2ca02c", "#1f77b4", "#9467bd",
                                             "#ff7f0e", "#8c564b", "#17becf"};
  if (estimator == "collaborative") return "#d62728";  // red, as in the thesis figures
  return kPalette[index % std::size(kPalette)];
}

// Plot frame mapping data coordinates to an SVG canvas.
struct Canvas {
  double x0, x1, y0, y1;  // data range
  double w = 800, h = 600, m = 60;
  [[nodiscard]] double sx(double x) const { return m + (x - x0) / (x1 - x0) * (w - 2 * m); }
  [[nodiscard]] double sy(double y) const { return h - m - (y - y0) / (y1 - y0) * (h - 2 * m); }
  [[nodiscard]] double scale() const { return (w - 2 * m) / (x1 - x0); }
};

std::string svg_header(const Canvas& c, const std::string& title) {
  return fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" "
      "font-family=\"sans-serif\" font-size=\"12\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{}\" y=\"20\" "
      "font-size=\"15\">{}</text>\n",
      c.w, c.h, c.m, title);
}

std::string axes(const Canvas& c, const std::string& xlabel, const std::string& ylabel,
                 double tick) {
  std::string s;
  // Grid lines at every tick; a label only every `every`-th line so labels stay >= 55 px
  // apart. Ticks are integer multiples (no accumulated rounding: 0 prints as 0).
  const double tick_px = std::abs(c.sx(tick) - c.sx(0.0));
  const long every = std::max(1L, static_cast<long>(std::ceil(55.0 / std::max(tick_px, 1e-9))));
  const auto label = [](double v) {
    return std::abs(v) < 1e-6 ? 0.0 : std::round(v * 10.0) / 10.0;
  };
  for (long k = static_cast<long>(std::ceil(c.x0 / tick)); k * tick <= c.x1 + 1e-9; ++k) {
    const double x = k * tick;
    s += fmt::format(
        "<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" stroke=\"#ddd\"/>\n",
        c.sx(x), c.sy(c.y0), c.sy(c.y1));
    if (k % every == 0)
      s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{:g}</text>\n",
                       c.sx(x), c.sy(c.y0) + 15, label(x));
  }
  for (long k = static_cast<long>(std::ceil(c.y0 / tick)); k * tick <= c.y1 + 1e-9; ++k) {
    const double y = k * tick;
    s += fmt::format(
        "<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"#ddd\"/>\n",
        c.sx(c.x0), c.sy(y), c.sx(c.x1));
    if (k % every == 0)
      s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{:g}</text>\n",
                       c.sx(c.x0) - 4, c.sy(y), label(y));
  }
  s += fmt::format(
      "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>\n", c.m,
      c.m, c.w - 2 * c.m, c.h - 2 * c.m);
  s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", c.w / 2, c.h - 15,
                   xlabel);
  s += fmt::format(
      "<text x=\"15\" y=\"{}\" transform=\"rotate(-90 15 {})\" text-anchor=\"middle\">{}</text>\n",
      c.h / 2, c.h / 2, ylabel);
  return s;
}

std::string legend(const std::vector<std::pair<std::string, std::string>>& entries,
                   const Canvas& c) {
  std::string s;
  double y = c.m + 15;
  for (const auto& [name, colour] : entries) {
    s += fmt::format(
        "<circle cx=\"{}\" cy=\"{}\" r=\"4\" fill=\"{}\"/><text x=\"{}\" y=\"{}\">{}</text>\n",
        c.w - c.m - 110, y - 4, colour, c.w - c.m - 100, y, name);
    y += 16;
  }
  return s;
}

// 2σ ellipse of a 2x2 covariance (eigen-decomposition in closed form).
std::string ellipse(const Canvas& c, Eigen::Vector2d centre, const std::array<double, 4>& cov,
                    const char* colour) {
  const double a = cov[0], b = 0.5 * (cov[1] + cov[2]), d = cov[3];
  if (!(a >= 0 && d >= 0) || a + d <= 0) return "";
  const double tr = 0.5 * (a + d),
               disc = std::sqrt(std::max(0.0, 0.25 * (a - d) * (a - d) + b * b));
  const double l1 = tr + disc, l2 = std::max(0.0, tr - disc);
  const double angle = 0.5 * std::atan2(2 * b, a - d) * 180.0 / std::numbers::pi;
  return fmt::format(
      "<ellipse cx=\"{:.1f}\" cy=\"{:.1f}\" rx=\"{:.2f}\" ry=\"{:.2f}\" transform=\"rotate({:.2f} "
      "{:.1f} {:.1f})\" "
      "fill=\"none\" stroke=\"{}\" stroke-opacity=\"0.6\"/>\n",
      c.sx(centre.x()), c.sy(centre.y()), 2 * std::sqrt(l1) * c.scale(),
      2 * std::sqrt(l2) * c.scale(), -angle, c.sx(centre.x()), c.sy(centre.y()), colour);
}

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

// The estimators in order of first appearance, each with its plot colour.
struct Legend {
  std::vector<std::string> names;
  std::vector<std::pair<std::string, std::string>> keyed;  // name, colour

  explicit Legend(const std::vector<EstimateRecord>& estimates) {
    for (const auto& e : estimates)
      if (std::find(names.begin(), names.end(), e.estimator) == names.end())
        names.push_back(e.estimator);
    for (const auto& n : names) keyed.emplace_back(n, colour(n));
  }
  [[nodiscard]] const char* colour(const std::string& name) const {
    return colour_of(name, static_cast<std::size_t>(std::find(names.begin(), names.end(), name) -
                                                    names.begin()));
  }
};

// One trial's plotted data.
struct TrialPlot {
  const std::string& scenario;
  const std::string& trial;
  const std::vector<EstimateRecord>& estimates;
  const std::vector<UnitMarker>& markers;
  const std::vector<Eigen::Vector2d>* path;  // the truth path, when one was added
  const Legend& legend;
};

// Equal axis scale over everything drawn, with a margin; the canvas and its span (mm).
std::pair<Canvas, double> estimates_canvas(const TrialPlot& p) {
  double x0 = std::numeric_limits<double>::max(), x1 = -x0, y0 = x0, y1 = -x0;
  auto grow = [&](const Eigen::Vector2d& q) {
    x0 = std::min(x0, q.x());
    x1 = std::max(x1, q.x());
    y0 = std::min(y0, q.y());
    y1 = std::max(y1, q.y());
  };
  for (const auto& e : p.estimates)
    if (e.trial == p.trial) {
      grow(e.truth);
      grow(e.estimate);
    }
  for (const auto& u : p.markers)
    if (u.trial == p.trial) grow(u.pose.position());
  if (p.path)
    for (auto q : *p.path) grow(q);
  const double pad = 500, span = std::max(x1 - x0, y1 - y0) + 2 * pad;
  return {Canvas{x0 - pad, x0 - pad + span, y0 - pad, y0 - pad + span, 800, 800, 60}, span};
}

std::string estimate_marks(const Canvas& c, const TrialPlot& p) {
  std::string svg;
  for (const auto& e : p.estimates) {
    if (e.trial != p.trial) continue;
    const char* col = p.legend.colour(e.estimator);
    svg += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"2\" fill=\"{}\"/>\n",
                       c.sx(e.estimate.x()), c.sy(e.estimate.y()), col);
    svg += ellipse(c, e.estimate, e.cov, col);
    if (geometry::distance(e.estimate, e.truth) >
        304.8)  // outliers joined to their truth, as in Figs. 5.3–5.6
      svg += fmt::format(
          "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"{}\" "
          "stroke-dasharray=\"4 3\"/>\n",
          c.sx(e.estimate.x()), c.sy(e.estimate.y()), c.sx(e.truth.x()), c.sy(e.truth.y()), col);
  }
  std::set<std::pair<double, double>> truths;
  for (const auto& e : p.estimates)
    if (e.trial == p.trial && !p.path) truths.insert({e.truth.x(), e.truth.y()});
  for (const auto& [tx, ty] : truths)
    svg += fmt::format("<path d=\"M{0:.1f} {1:.1f}h8M{2:.1f} {3:.1f}v8\" stroke=\"black\"/>\n",
                       c.sx(tx) - 4, c.sy(ty), c.sx(tx), c.sy(ty) - 4);
  return svg;
}

std::string unit_marks(const Canvas& c, const TrialPlot& p) {
  std::string svg;
  for (const auto& u : p.markers) {
    if (u.trial != p.trial) continue;
    const double px = c.sx(u.pose.x_mm), py = c.sy(u.pose.y_mm), L = 18;
    svg += fmt::format(
        "<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"6\" fill=\"{}\" stroke=\"black\"/>"
        "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"black\" "
        "stroke-width=\"2\"/>"
        "<text x=\"{:.1f}\" y=\"{:.1f}\">{}</text>\n",
        px, py, u.known ? "#444" : "white", px, py, px + L * std::cos(u.pose.phi_rad),
        py - L * std::sin(u.pose.phi_rad), px + 8, py - 8, u.id);
  }
  return svg;
}

// Estimates vs truth, equal axis scale, tile grid, unit markers, 2σ ellipses.
std::string estimates_svg(const TrialPlot& p) {
  const auto [c, span] = estimates_canvas(p);
  std::string svg =
      svg_header(c, fmt::format("{} {}: estimates vs truth (2σ ellipses)", p.scenario, p.trial));
  svg += axes(c, "x (mm)", "y (mm)", 304.8 * std::max(1.0, std::round(span / 304.8 / 16)));
  if (p.path) {
    std::string pts;
    for (auto q : *p.path) pts += fmt::format("{:.1f},{:.1f} ", c.sx(q.x()), c.sy(q.y()));
    svg += fmt::format(
        "<polyline points=\"{}\" fill=\"none\" stroke=\"black\" stroke-width=\"1.5\"/>\n", pts);
  }
  svg += estimate_marks(c, p);
  svg += unit_marks(c, p);
  return svg + legend(p.legend.keyed, c) + "</svg>\n";
}

// RMSE vs distance with the thesis's 0.25/0.5/0.75/1 % bounds, zoomed to 0..200 mm; empty
// when no group of the trial repeats.
std::string rmse_svg(const TrialPlot& p, const std::vector<GroupRmse>& rmse) {
  std::vector<GroupRmse> rows;
  for (const auto& g : rmse)
    if (g.trial == p.trial && g.n > 1) rows.push_back(g);
  if (rows.empty()) return "";
  double rmax = 0;
  for (const auto& g : rows) rmax = std::max(rmax, g.range_mm);
  Canvas r{0, std::max(1000.0, std::ceil(rmax / 1000) * 1000), 0, 200, 800, 500, 60};
  std::string s =
      svg_header(r, fmt::format("{} {}: position RMSE vs distance", p.scenario, p.trial));
  s += axes(r, "distance to the sensor (mm)", "RMSE (mm)", 1000);
  for (double pct : {0.25, 0.5, 0.75, 1.0}) {
    const double xe = std::min(r.x1, 200.0 / (pct / 100));
    s += fmt::format(
        "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#888\" "
        "stroke-dasharray=\"6 4\"/>"
        "<text x=\"{:.1f}\" y=\"{:.1f}\" fill=\"#555\">{}%</text>\n",
        r.sx(0), r.sy(0), r.sx(xe), r.sy(xe * pct / 100), r.sx(xe) - 30, r.sy(xe * pct / 100) - 4,
        pct);
  }
  for (const auto& g : rows)
    if (g.rmse_mm <= 200)
      s += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3\" fill=\"{}\"/>\n",
                       r.sx(g.range_mm), r.sy(g.rmse_mm), p.legend.colour(g.estimator));
  return s + legend(p.legend.keyed, r) + "</svg>\n";
}

}  // namespace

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

  std::set<std::string> trials;
  for (const auto& e : estimates_) trials.insert(e.trial);
  const Legend keyed(estimates_);
  const auto rmse = group_rmse(estimates_);
  for (const auto& trial : trials) {
    const auto path = paths_.find(trial);
    const TrialPlot plot{
        scenario_, trial, estimates_, markers_, path == paths_.end() ? nullptr : &path->second,
        keyed};
    const std::string stem = plot.path ? "tracking_" : "estimates_";
    SWARMLOC_TRY(write_file(dir / (stem + trial + ".svg"), estimates_svg(plot), out));
    if (const auto s = rmse_svg(plot, rmse); !s.empty())
      SWARMLOC_TRY(write_file(dir / ("rmse_" + trial + ".svg"), s, out));
  }
  if (!table_.empty())
    SWARMLOC_TRY(write_file(dir / "inter_calibration.txt", inter_calibration_table(table_), out));
  return out;
}

}  // namespace swarmloc::sim
