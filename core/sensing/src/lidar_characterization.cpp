#include "swarmloc/sensing/lidar_characterization.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

namespace swarmloc::sensing {

using hal::ErrorKind;
using hal::make_error;

namespace {

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) {
    const auto a = cell.find_first_not_of(" \t\r");
    const auto b = cell.find_last_not_of(" \t\r");
    out.push_back(a == std::string::npos ? std::string() : cell.substr(a, b - a + 1));
  }
  return out;
}

bool parse_double(const std::string& s, double& v) {
  if (s.empty()) return false;
  try {
    std::size_t used = 0;
    v = std::stod(s, &used);
    return used == s.size() && std::isfinite(v);
  } catch (const std::exception&) {
    return false;
  }
}

double quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const double f = pos - static_cast<double>(i);
  if (i + 1 >= sorted.size()) return sorted.back();
  return sorted[i] + f * (sorted[i + 1] - sorted[i]);
}

}  // namespace

hal::Result<std::vector<CharacterizationSample>> read_characterization_csv(
    std::istream& in, std::string_view source) {
  const std::string src(source);
  std::vector<CharacterizationSample> out;
  int col_true = 0, col_reading = 1, col_valid = -1;
  bool header_seen = false;
  std::string line;
  std::size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (auto h = line.find('#'); h != std::string::npos) line.erase(h);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    auto cells = split_csv(line);
    double probe = 0;
    if (!header_seen && out.empty() && !parse_double(cells[0], probe)) {
      header_seen = true;
      col_true = col_reading = col_valid = -1;
      for (std::size_t i = 0; i < cells.size(); ++i) {
        if (cells[i] == "true_mm") col_true = static_cast<int>(i);
        if (cells[i] == "reading_cm" || cells[i] == "distance_cm")
          col_reading = static_cast<int>(i);
        if (cells[i] == "valid") col_valid = static_cast<int>(i);
      }
      if (col_true < 0 || col_reading < 0)
        return make_error(ErrorKind::invalid_argument,
                          src + ":" + std::to_string(lineno) +
                              ": header must name columns true_mm and reading_cm");
      continue;
    }
    const int need = std::max({col_true, col_reading, col_valid});
    if (static_cast<int>(cells.size()) <= need)
      return make_error(ErrorKind::invalid_argument, src + ":" + std::to_string(lineno) +
                                                         ": expected " + std::to_string(need + 1) +
                                                         " columns, found " +
                                                         std::to_string(cells.size()));
    CharacterizationSample s;
    if (!parse_double(cells[static_cast<std::size_t>(col_true)], s.true_mm) || s.true_mm <= 0)
      return make_error(ErrorKind::invalid_argument, src + ":" + std::to_string(lineno) +
                                                         ": true_mm '" +
                                                         cells[static_cast<std::size_t>(col_true)] +
                                                         "' is not a positive number");
    if (!parse_double(cells[static_cast<std::size_t>(col_reading)], s.reading_cm))
      return make_error(ErrorKind::invalid_argument,
                        src + ":" + std::to_string(lineno) + ": reading_cm '" +
                            cells[static_cast<std::size_t>(col_reading)] + "' is not a number");
    if (col_valid >= 0) {
      const std::string& v = cells[static_cast<std::size_t>(col_valid)];
      if (v == "1" || v == "true")
        s.valid = true;
      else if (v == "0" || v == "false")
        s.valid = false;
      else
        return make_error(
            ErrorKind::invalid_argument,
            src + ":" + std::to_string(lineno) + ": valid '" + v + "' must be 0/1 or true/false");
    }
    out.push_back(s);
  }
  if (out.empty()) return make_error(ErrorKind::invalid_argument, src + ": no samples");
  return out;
}

hal::Result<std::vector<CharacterizationSample>> read_characterization_csv(
    const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in)
    return hal::errno_error("cannot open characterization recording '" + path.string() + "'",
                            errno);
  return read_characterization_csv(in, path.string());
}

namespace {

// The readings at one true distance d (sorted here) against the fitted model; adds their
// squared residuals to `sq`.
DistanceStats distance_stats(double d, std::vector<double>& v, std::size_t invalid,
                             const LidarModel& model, double& sq) {
  DistanceStats st;
  st.true_mm = d;
  st.invalid = invalid;
  st.n = v.size();
  if (v.empty()) return st;
  std::sort(v.begin(), v.end());
  double sum = 0;
  for (double x : v) sum += x;
  st.mean_cm = sum / static_cast<double>(v.size());
  double ss = 0;
  for (double x : v) {
    ss += (x - st.mean_cm) * (x - st.mean_cm);
    const double r = x - model.reading_cm(d);
    sq += r * r;
  }
  st.sd_cm = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
  st.min_cm = v.front();
  st.max_cm = v.back();
  st.q1_cm = quantile(v, 0.25);
  st.median_cm = quantile(v, 0.5);
  st.q3_cm = quantile(v, 0.75);
  st.residual_cm = st.mean_cm - model.reading_cm(d);
  return st;
}

// A LIDAR-Lite v3 reads about 1 cm per 10 mm (thesis §3.4.2.1: k = 0.0996..0.1007 for the
// three units), so a slope far from 0.1 cm/mm is a column in the wrong unit, not a sensor.
hal::Status check_slope_units(double k) {
  constexpr double kNominal = 0.1;  // cm per mm
  const double ratio = k / kNominal;
  if (ratio > 1.0 / 3.0 && ratio < 3.0) return {};
  std::string cause;
  if (ratio >= 3.0 && ratio < 30.0)
    cause = "true_mm looks like centimetres (or reading_cm like millimetres)";
  else if (ratio >= 300.0 && ratio < 3000.0)
    cause = "true_mm looks like metres";
  else if (ratio > 1.0 / 30.0 && ratio <= 1.0 / 3.0)
    cause = "reading_cm looks like decimetres (or true_mm like tenths of a millimetre)";
  else if (ratio > 1.0 / 300.0 && ratio <= 1.0 / 30.0)
    cause = "reading_cm looks like metres";
  else
    cause = "check the units of both columns";
  char what[160];
  std::snprintf(what, sizeof what,
                "characterization: fitted k = %.4g cm per mm, %.3g times the LIDAR-Lite's ~0.1 "
                "(1 cm per 10 mm): ",
                k, ratio);
  return make_error(ErrorKind::invalid_argument, what + cause);
}

}  // namespace

hal::Result<Characterization> characterize(std::span<const CharacterizationSample> samples,
                                           const CharacterizeOptions& options) {
  Characterization c;
  c.samples = samples.size();
  std::map<double, std::vector<double>> by_distance;
  std::map<double, std::size_t> invalid_at;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  std::size_t n = 0;
  for (const auto& s : samples) {
    if (!s.valid || s.reading_cm <= options.no_return_cm) {
      ++c.invalid;
      ++invalid_at[s.true_mm];
      by_distance[s.true_mm];
      continue;
    }
    by_distance[s.true_mm].push_back(s.reading_cm);
    sx += s.true_mm;
    sy += s.reading_cm;
    sxx += s.true_mm * s.true_mm;
    sxy += s.true_mm * s.reading_cm;
    ++n;
  }
  std::size_t distinct = 0;
  for (const auto& [d, v] : by_distance) distinct += v.empty() ? 0 : 1;
  if (distinct < 2)
    return make_error(
        ErrorKind::invalid_argument,
        "characterization needs valid readings at two or more distinct true distances (found " +
            std::to_string(distinct) + ")");
  const double nn = static_cast<double>(n);
  const double denom = nn * sxx - sx * sx;
  c.model.k = (nn * sxy - sx * sy) / denom;
  c.model.b = (sy - c.model.k * sx) / nn;
  c.model.unit = options.unit;
  c.model.landmark_radius_mm = options.landmark_radius_mm;
  if (!(c.model.k > 0))
    return make_error(ErrorKind::invalid_argument,
                      "characterization: fitted k = " + std::to_string(c.model.k) +
                          " is not positive; are the true_mm and reading_cm columns swapped?");
  SWARMLOC_TRY(check_slope_units(c.model.k));

  std::vector<InterpolatedTable::Point> sigma;
  double sq = 0;
  for (auto& [d, v] : by_distance) {
    c.distances.push_back(distance_stats(d, v, invalid_at[d], c.model, sq));
    const DistanceStats& st = c.distances.back();
    // An integer-cm sensor at one distance can read the same value every time: σ = 0
    // would claim perfect knowledge, so the table keeps the resolution floor of the
    // rounding (1 cm / √12).
    if (!v.empty() && v.size() >= options.min_readings_for_sigma)
      sigma.push_back({d, std::max(st.sd_cm, 1.0 / std::sqrt(12.0))});
  }
  c.rms_residual_cm = std::sqrt(sq / nn);
  if (sigma.empty())
    return make_error(ErrorKind::invalid_argument,
                      "characterization: no distance has " +
                          std::to_string(options.min_readings_for_sigma) +
                          " valid readings to estimate sigma from");
  SWARMLOC_TRY_ASSIGN(c.model.sigma_cm, InterpolatedTable::create(std::move(sigma), "sigma_cm"));
  return c;
}

}  // namespace swarmloc::sensing
