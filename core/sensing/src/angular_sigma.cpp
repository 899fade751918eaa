#include "swarmloc/sensing/angular_sigma.hpp"

#include "model_sections.hpp"
#include "swarmloc/hal/units.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace swarmloc::sensing {

using hal::ErrorKind;

namespace {

// Message text without a formatting library (this target links only hal and yaml-cpp).
template <class... A>
std::string cat(const A&... parts) {
  std::ostringstream os;
  (os << ... << parts);
  return os.str();
}

using hal::wrap_angle;  // θ' = ((θ + π) mod 2π) − π (§3.4.2.2)

struct CircularStats {
  double mean = 0.0;
  double sample_sigma = 0.0;
};

// Mean on the circle (atan2 of the summed unit vectors), σ from the wrapped residuals.
hal::Result<CircularStats> circular_stats(std::span<const double> theta, std::string_view what) {
  double s = 0.0;
  double c = 0.0;
  for (double t : theta) {
    if (!std::isfinite(t))
      return hal::make_error(ErrorKind::invalid_argument, cat(what, ": a non-finite bearing"));
    s += std::sin(t);
    c += std::cos(t);
  }
  if (std::hypot(s, c) < 1e-9 * static_cast<double>(theta.size()))
    return hal::make_error(ErrorKind::invalid_argument,
                           cat(what, ": bearings spread over the whole circle have no mean"));
  CircularStats st;
  st.mean = wrap_angle(std::atan2(s, c));
  if (theta.size() > 1) {
    double ss = 0.0;
    for (double t : theta) {
      const double r = wrap_angle(t - st.mean);
      ss += r * r;
    }
    st.sample_sigma = std::sqrt(ss / static_cast<double>(theta.size() - 1));
  }
  return st;
}

}  // namespace

double BearingEstimate::sigma_rad() const {
  return std::sqrt(variance_rad2);
}

hal::Status AngularSigmaModel::validate() const {
  for (const auto& p : sigma_rad.points())
    if (!(p.y > 0.0) || !std::isfinite(p.y))
      return hal::make_error(ErrorKind::invalid_argument,
                             cat("angular sigma table of ", unit.empty() ? "unit" : unit, ": σ at ",
                                 p.x, " mm must be > 0, got ", p.y));
  return {};
}

hal::Result<BearingEstimate> AngularSigmaModel::estimate(std::span<const double> theta_rad,
                                                         double distance_mm) const {
  if (theta_rad.empty())
    return hal::make_error(ErrorKind::invalid_argument, "bearing estimate: no readings");
  if (!std::isfinite(distance_mm))
    return hal::make_error(ErrorKind::invalid_argument, "bearing estimate: non-finite distance");
  SWARMLOC_TRY_ASSIGN(const CircularStats st, circular_stats(theta_rad, "bearing estimate"));
  const double sigma = sigma_at(distance_mm);
  BearingEstimate e;
  e.n = theta_rad.size();
  e.theta_rad = st.mean;
  e.variance_rad2 = sigma * sigma / static_cast<double>(e.n);  // eq. 3.6
  return e;
}

hal::Result<AngularSigmaModel> characterize_angular(std::string unit,
                                                    std::span<const AngularSample> samples,
                                                    std::size_t min_readings) {
  if (samples.empty())
    return hal::make_error(ErrorKind::invalid_argument, "angular characterization: no positions");
  std::vector<const AngularSample*> sorted;
  for (const auto& s : samples) sorted.push_back(&s);
  std::sort(sorted.begin(), sorted.end(), [](const AngularSample* a, const AngularSample* b) {
    return a->distance_mm < b->distance_mm;
  });
  std::vector<InterpolatedTable::Point> pts;
  for (const auto* s : sorted) {
    const std::string what = cat("angular characterization at ", s->distance_mm, " mm");
    if (!std::isfinite(s->distance_mm) || s->distance_mm <= 0.0)
      return hal::make_error(ErrorKind::invalid_argument, what + ": distance must be > 0");
    if (s->theta_rad.size() < std::max<std::size_t>(min_readings, 2))
      return hal::make_error(ErrorKind::invalid_argument,
                             cat(what, ": ", s->theta_rad.size(), " readings, at least ",
                                 std::max<std::size_t>(min_readings, 2), " needed"));
    SWARMLOC_TRY_ASSIGN(const CircularStats st, circular_stats(s->theta_rad, what));
    if (!(st.sample_sigma > 0.0))
      return hal::make_error(ErrorKind::invalid_argument,
                             what + ": all readings equal, σ would be 0 (use more readings)");
    pts.push_back({s->distance_mm, st.sample_sigma});
  }
  AngularSigmaModel m;
  SWARMLOC_TRY_ASSIGN(m.sigma_rad,
                      InterpolatedTable::create(std::move(pts), "angular characterization"));
  m.unit = std::move(unit);
  return m;
}

std::string to_yaml(const AngularSigmaModel& m) {
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "unit" << YAML::Value << m.unit;
  out << YAML::Key << "sigma_rad" << YAML::Value << YAML::BeginSeq;
  for (const auto& p : m.sigma_rad.points())
    out << YAML::Flow << YAML::BeginSeq << p.x << p.y << YAML::EndSeq;
  out << YAML::EndSeq << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

AngularSigmaModel read_angular_sigma(const config::Section& s) {
  AngularSigmaModel m;
  s.get("unit", m.unit);
  m.sigma_rad = read_table(s, "sigma_rad", "[distance_mm, sigma_rad]");
  if (auto v = m.validate(); !v)
    s.reader().fail(s.at("sigma_rad"), s.path("sigma_rad"), v.error().message);
  return m;
}

hal::Result<AngularSigmaModel> angular_sigma_from_yaml(const std::string& text,
                                                       std::string_view source) {
  return config::parse_document<AngularSigmaModel>(
      text, std::string(source), [](const config::Reader& r, const YAML::Node& root) {
        return read_angular_sigma(config::Section(r, root, "", {"unit", "sigma_rad"}));
      });
}

hal::Result<AngularSigmaModel> load_angular_sigma(const std::filesystem::path& path) {
  const auto text = config::read_text_file(path);
  if (!text) return text.error().with_context(cat(path.string(), ": cannot open"));
  return angular_sigma_from_yaml(*text, path.string());
}

}  // namespace swarmloc::sensing
