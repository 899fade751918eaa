// Scenario reports: report.json (metrics), CSVs of every estimate and measurement, figures as
// SVG and PNG (estimates vs truth with magnified errors and 2σ covariance ellipses as in
// thesis Figs. 3.1 and 5.3–5.6, RMSE vs distance per sensor with the 0.25–1 % bounds of
// Figs. 5.7–5.10, the inter-calibration RMSE of Fig. 5.28, tracking traces as in Fig. 5.23,
// the error over time of a moving target or swarm) and a Table 5.4-style text table.
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "swarmloc/geometry/pose2.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::sim {

struct EstimateRecord {
  std::string trial;      // e.g. "trial-1" or "speed-100"
  std::string group;      // what repeats: a grid position "p17", a time step, ...
  std::string estimator;  // "S1", "S2" (individual), "collaborative", a plugin name...
  std::string target;     // the unit or landmark estimated
  double t = 0.0;
  Eigen::Vector2d truth = Eigen::Vector2d::Zero(), estimate = Eigen::Vector2d::Zero();
  std::optional<double> truth_phi, estimate_phi;
  std::array<double, 4> cov{};  // 2x2 position covariance, row-major (mm²)
  double range_mm = 0.0;        // distance the % error is taken against
};

struct MeasurementRecord {
  std::string trial, from, to;
  double t = 0.0;
  double rho = 0.0, theta = 0.0, sigma_rho = 0.0, sigma_theta = 0.0;
  double true_rho = 0.0, true_theta = 0.0;
};

struct UnitMarker {  // drawn on the estimate plots
  std::string trial, id;
  geometry::Pose2 pose;
  bool known = false;
};

// One row of the Table 5.4-style table.
struct InterCalibrationRow {
  std::string trial;
  int n = 0;
  double u_mean = 0, u_err = 0, v_mean = 0, v_err = 0;
  double position_rmse_mm = 0, distance_mm = 0;
  double phi_mean = 0, phi_err = 0, phi_sigma = 0, phi_rmse = 0;
};

// Per-group RMSE of position errors (eq. 5.2) for one estimator in one trial.
struct GroupRmse {
  std::string trial, group, estimator;
  double range_mm = 0, rmse_mm = 0;
  std::size_t n = 0;
  [[nodiscard]] double pct() const { return range_mm > 0 ? 100.0 * rmse_mm / range_mm : 0.0; }
};
std::vector<GroupRmse> group_rmse(const std::vector<EstimateRecord>& estimates);
// Median of RMSE / range [%] over groups of `estimator` with range <= max_range_mm (the
// thesis's working range of 8 m); nullopt without any such group.
std::optional<double> median_rmse_pct(const std::vector<GroupRmse>& rmse,
                                      const std::string& estimator, double max_range_mm = 8000.0);
// Rows for the Table 5.4 format from repeated inter-calibrated poses of one unit (eq. 5.3, 5.4).
InterCalibrationRow inter_calibration_row(const std::string& trial,
                                          const std::vector<geometry::Pose2>& estimates,
                                          geometry::Pose2 truth, double distance_mm);
std::string inter_calibration_table(const std::vector<InterCalibrationRow>& rows);

// report.json's layout version: raised when a key is renamed or removed or changes its type or
// unit (adding a key keeps it). 2: counts are JSON integers, "provenance" added.
inline constexpr int kReportSchemaVersion = 2;

// The factor the map figures magnify errors and 2σ ellipses by: a 1-2-5 number that makes the
// 90th-percentile error (or 2σ semi-axis) about 0.45 of the spacing between true positions.
[[nodiscard]] double error_magnification(const std::vector<const EstimateRecord*>& estimates,
                                         double spacing_mm);

// estimates.csv: one row per estimate record, with its error (the columns of docs/simulator.md).
[[nodiscard]] std::string estimates_csv(const std::vector<EstimateRecord>& estimates);

class Report {
 public:
  explicit Report(std::string scenario) : scenario_(std::move(scenario)) {}

  void add(EstimateRecord e) { estimates_.push_back(std::move(e)); }
  void add(MeasurementRecord m) { measurements_.push_back(std::move(m)); }
  void add(UnitMarker u) { markers_.push_back(std::move(u)); }
  void add(InterCalibrationRow r) { table_.push_back(std::move(r)); }
  // Metrics go to report.json under "metrics", replacing one of the same key. A value may hold
  // non-finite numbers: report.json has null in their place and names them in "non_finite"
  // (see metrics_json()).
  void set_metric(const std::string& key, double value) { metrics_[key] = value; }
  void set_metric(const std::string& key, nlohmann::json value) {
    metrics_[key] = std::move(value);
  }
  // Every member of a JSON object, as set_metric(member, value).
  void set_metrics(const nlohmann::json& object);
  // What the run was made from (version, commit, scenario, seed, estimator, options), written
  // to report.json as "provenance" (docs/cli.md, "sim").
  void set_provenance(nlohmann::json provenance) { provenance_ = std::move(provenance); }
  // A reference path drawn under the tracking plot of `trial` (the robot's true track).
  void add_truth_path(const std::string& trial, std::vector<Eigen::Vector2d> path) {
    paths_[trial] = std::move(path);
  }

  // {"schema_version": kReportSchemaVersion, "scenario": ..., "provenance": {...} (when set),
  // "metrics": {...}} as JSON text, numbers spelled by jsonfmt (no float noise). JSON has no NaN or
  // infinity: a non-finite number is written as null (what a reader takes for "no value"), and a
  // top-level "non_finite" object, present only then, maps its dotted path ("tracked_fraction.100")
  // to "nan", "inf" or "-inf", so a null from an undefined result (0/0) can be told from an absent
  // one.
  [[nodiscard]] std::string metrics_json() const;

  // Writes report.json, estimates.csv, measurements.csv and, each as .svg and .png,
  // estimates_<trial> (tracking_<trial> when a truth path was given), rmse_<trial> (a still
  // target, per sensor), error_<trial> (a moving target or swarm), rmse_inter_calibration
  // and inter_calibration.txt (when rows were added). Returns the files written.
  hal::Result<std::vector<std::filesystem::path>> write(const std::filesystem::path& dir) const;

  [[nodiscard]] const std::vector<EstimateRecord>& estimates() const { return estimates_; }
  [[nodiscard]] const std::vector<MeasurementRecord>& measurements() const { return measurements_; }

 private:
  std::string scenario_;
  std::vector<EstimateRecord> estimates_;
  std::vector<MeasurementRecord> measurements_;
  std::vector<UnitMarker> markers_;
  std::vector<InterCalibrationRow> table_;
  nlohmann::json metrics_ = nlohmann::json::object();
  nlohmann::json provenance_;
  std::map<std::string, std::vector<Eigen::Vector2d>> paths_;
};

}  // namespace swarmloc::sim
