#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include <fmt/format.h>

#include "swarmloc/sim/report.hpp"

using namespace swarmloc::sim;
using swarmloc::geometry::Pose2;

namespace {
std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}
}  // namespace

TEST_CASE("report: RMSE per position and the median percentage within the working range") {
  std::vector<EstimateRecord> e;
  // Position p1 at 2 m: errors 10 and 0 -> RMSE sqrt(50) = 7.07 mm = 0.354 %.
  e.push_back({"t1", "p1", "S1", "L1", 0, {2000, 0}, {2010, 0}, {}, {}, {}, 2000});
  e.push_back({"t1", "p1", "S1", "L1", 0, {2000, 0}, {2000, 0}, {}, {}, {}, 2000});
  // p2 at 4 m: error 40 -> 1 %; p3 at 9 m is beyond 8 m and ignored.
  e.push_back({"t1", "p2", "S1", "L1", 0, {4000, 0}, {4000, 40}, {}, {}, {}, 4000});
  e.push_back({"t1", "p3", "S1", "L1", 0, {9000, 0}, {9500, 0}, {}, {}, {}, 9000});
  const auto g = group_rmse(e);
  REQUIRE(g.size() == 3);
  CHECK(g[0].rmse_mm == Approx(std::sqrt(50.0)));
  CHECK(*median_rmse_pct(g, "S1") == Approx((0.35355 + 1.0) / 2).epsilon(1e-3));
  CHECK_FALSE(median_rmse_pct(g, "S2").has_value());
}

TEST_CASE(
    "report: the Table 5.4 row uses the average pose, the circular mean angle and eq. 5.4 RMSE") {
  const Pose2 truth{100, 200, 3.1};
  std::vector<Pose2> est{{110, 200, 3.13}, {90, 210, -3.13}};  // angles straddle ±π
  const auto r = inter_calibration_row("trial-1", est, truth, 5000);
  CHECK(r.n == 2);
  CHECK(r.u_mean == Approx(100));
  CHECK(r.v_err == Approx(5));
  CHECK(std::abs(r.phi_mean) == Approx(std::numbers::pi).margin(1e-9));
  CHECK(r.position_rmse_mm == Approx(std::sqrt((100 + 100 + 100) / 2.0)));
  const std::string table = inter_calibration_table({r});
  CHECK_THAT(table, Catch::Contains("trial-1"));
  CHECK_THAT(table, Catch::Contains("%)"));
}

TEST_CASE("report: writes report.json, CSVs and SVG plots a browser can open") {
  Report rep("thesis-5.1");
  rep.add(UnitMarker{"trial-1", "S1", {-91.6, -104.2, -0.0074}, true});
  for (int i = 0; i < 3; ++i)
    rep.add(EstimateRecord{"trial-1",
                           "p1",
                           i ? "S1" : "collaborative",
                           "L1",
                           0,
                           {2000, 500},
                           {2000.0 + i, 505},
                           {},
                           {},
                           {100, 10, 10, 400},
                           2000});
  rep.add(MeasurementRecord{"trial-1", "S1", "L1", 0.5, 2010, 0.25, 12, 0.002, 2000, 0.249});
  rep.add(InterCalibrationRow{"trial-1", 1});
  rep.set_metric("individual_rmse_pct_S1", 0.61);
  rep.set_metric("tracked_fraction", nlohmann::json{{"100", 0.95}});
  const auto dir = std::filesystem::temp_directory_path() / "swarmloc-report-test";
  std::filesystem::remove_all(dir);
  auto files = rep.write(dir);
  REQUIRE(files.ok());
  for (const char* f : {"report.json", "estimates.csv", "measurements.csv", "estimates_trial-1.svg",
                        "rmse_trial-1.svg", "inter_calibration.txt"})
    CHECK(std::filesystem::exists(dir / f));
  const auto j = nlohmann::json::parse(slurp(dir / "report.json"));
  CHECK(j["scenario"] == "thesis-5.1");
  CHECK(j["metrics"]["individual_rmse_pct_S1"] == 0.61);
  CHECK(j["metrics"]["tracked_fraction"]["100"] == 0.95);
  const std::string svg = slurp(dir / "estimates_trial-1.svg");
  CHECK_THAT(svg, Catch::StartsWith("<svg"));
  CHECK_THAT(svg, Catch::Contains("<ellipse"));
  CHECK_THAT(slurp(dir / "rmse_trial-1.svg"), Catch::Contains("0.25 %"));
  CHECK_THAT(slurp(dir / "measurements.csv"), Catch::Contains("trial-1,S1,L1,0.5000,2010.00"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("report: a NaN or infinite metric is null in valid JSON and named under non_finite") {
  Report rep("x");
  rep.set_metric("collaborative_rmse_pct", std::nan(""));
  rep.set_metric("tracked_fraction",
                 nlohmann::json{{"100", 0.5}, {"150", std::numeric_limits<double>::infinity()}});
  rep.set_metric("errors", nlohmann::json::array({1.0, -std::numeric_limits<double>::infinity()}));
  rep.set_metric("estimates", 3.0);
  const std::string text = rep.metrics_json();
  // nan / inf appear only as reasons, JSON strings, never as a bare (invalid) number.
  for (const char* bare : {": nan", ": inf", ": -inf", "NaN", "Infinity"})
    CHECK(text.find(bare) == std::string::npos);
  const auto j = nlohmann::json::parse(text);  // throws on invalid JSON
  CHECK(j["metrics"]["collaborative_rmse_pct"].is_null());
  CHECK(j["metrics"]["tracked_fraction"]["100"] == 0.5);
  CHECK(j["metrics"]["tracked_fraction"]["150"].is_null());
  CHECK(j["metrics"]["errors"][1].is_null());
  CHECK(j["metrics"]["estimates"] == 3.0);
  CHECK(j["non_finite"] == nlohmann::json{{"collaborative_rmse_pct", "nan"},
                                          {"tracked_fraction.150", "inf"},
                                          {"errors.1", "-inf"}});
}

TEST_CASE("report: finite metrics give no non_finite key") {
  Report rep("x");
  rep.set_metric("a", 1.5);
  rep.set_metrics(nlohmann::json{{"b", {{"S1", 2}}}, {"c", "gaussian"}});
  const auto j = nlohmann::json::parse(rep.metrics_json());
  CHECK_FALSE(j.contains("non_finite"));
  CHECK(j["metrics"] == nlohmann::json{{"a", 1.5}, {"b", {{"S1", 2}}}, {"c", "gaussian"}});
}

TEST_CASE("report: an unwritable directory is an error naming it") {
  Report rep("x");
  auto r = rep.write("/proc/swarmloc-cannot-write-here");
  REQUIRE_FALSE(r.ok());
  CHECK_THAT(r.error().message, Catch::Contains("/proc/swarmloc-cannot-write-here"));
}

TEST_CASE("report: report.json has its schema version and the provenance it was given") {
  Report rep("x");
  CHECK_FALSE(nlohmann::json::parse(rep.metrics_json()).contains("provenance"));
  rep.set_provenance({{"seed", 7}, {"plugin", "gaussian"}});
  rep.set_metric("ratio", 0.1 + 0.2);
  const auto j = nlohmann::json::parse(rep.metrics_json());
  CHECK(j["schema_version"] == swarmloc::sim::kReportSchemaVersion);
  CHECK(j["provenance"]["seed"] == 7);
  CHECK(rep.metrics_json().find("0.30000000000000004") == std::string::npos);  // jsonfmt
  CHECK(j["metrics"]["ratio"] == 0.3);
}

namespace {

std::uint32_t be32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) v = v << 8 | static_cast<unsigned char>(s[at + i]);
  return v;
}

// Two units and a 3 x 2 grid with ~10 mm errors, as in §5.1.
Report stationary_report() {
  Report rep("thesis-5.1");
  rep.add(UnitMarker{"trial-1", "S1", {-91.6, -104.2, 0}, true});
  rep.add(UnitMarker{"trial-1", "S2", {-91.0, 498.2, 0}, true});
  for (int gx = 0; gx < 3; ++gx)
    for (int gy = 0; gy < 2; ++gy)
      for (const char* est : {"S1", "S2", "collaborative"})
        for (int i = 0; i < 3; ++i) {
          const Eigen::Vector2d truth{662.6 + 609.6 * gx, -251.8 + 609.6 * gy};
          rep.add(EstimateRecord{"trial-1",
                                 fmt::format("x{}y{}", gx, gy),
                                 est,
                                 "L1",
                                 0,
                                 truth,
                                 truth + Eigen::Vector2d{8.0 - 4 * i, 3.0 * i},
                                 {},
                                 {},
                                 {25, 0, 0, 16},
                                 1000});
        }
  rep.add(MeasurementRecord{"trial-1", "S1", "L1", 0.5, 2010, 0.25, 12, 0.002, 2000, 0.249});
  return rep;
}

}  // namespace

TEST_CASE("report: every figure is written as SVG and as a valid PNG beside it") {
  const auto dir = std::filesystem::temp_directory_path() / "swarmloc-report-png-test";
  std::filesystem::remove_all(dir);
  auto files = stationary_report().write(dir);
  REQUIRE(files.ok());
  int svgs = 0;
  for (const auto& f : *files) {
    if (f.extension() != ".svg") continue;
    ++svgs;
    auto png = f;
    png.replace_extension(".png");
    REQUIRE(std::filesystem::exists(png));
    const std::string bytes = slurp(png);
    REQUIRE(bytes.size() > 24);
    CHECK(bytes.substr(0, 8) == "\x89PNG\r\n\x1a\n");
    CHECK(be32(bytes, 16) >= 1000);  // width, at twice the SVG's pixels
    CHECK(be32(bytes, 20) >= 600);
  }
  CHECK(svgs == 2);  // estimates_trial-1, rmse_trial-1
  std::filesystem::remove_all(dir);
}

TEST_CASE("report: the estimates figure states its magnification and has a legend entry per mark") {
  const auto dir = std::filesystem::temp_directory_path() / "swarmloc-report-map-test";
  std::filesystem::remove_all(dir);
  REQUIRE(stationary_report().write(dir).ok());
  const std::string svg = slurp(dir / "estimates_trial-1.svg");
  // ~10 mm errors and 2σ, true positions a few hundred mm apart on this small figure: ×10.
  CHECK_THAT(svg, Catch::Contains("errors and 2σ ellipses magnified ×10"));
  const auto legend = svg.find("<g class=\"legend\">");
  REQUIRE(legend != std::string::npos);
  for (const char* entry : {">S1 estimate (error ×10)<", ">S2 estimate (error ×10)<",
                            ">collaborative estimate (error ×10)<", ">2σ ellipse ×10<",
                            ">true position<", ">known unit, heading<"})
    CHECK(svg.find(entry, legend) != std::string::npos);
  // Ticks are round numbers, never multiples of the 304.8 mm tile.
  CHECK(svg.find(">609.6<") == std::string::npos);
  CHECK(svg.find(">304.8<") == std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("report: the magnification is a 1-2-5 factor from the 90th-percentile error") {
  std::vector<EstimateRecord> recs(10);
  std::vector<const EstimateRecord*> ptrs;
  for (int i = 0; i < 10; ++i) {
    recs[i].estimate = {i < 9 ? 10.0 : 2000.0, 0};  // the last is an outlier: ignored
    ptrs.push_back(&recs[i]);
  }
  // 0.45 · 609.6 / 10 = 27.4 → 20.
  CHECK(error_magnification(ptrs, 609.6) == 20);
  // A 2σ semi-axis larger than the error sets the size: 2·sqrt(400) = 40 → 6.9 → 5.
  for (auto& r : recs) r.cov = {400, 0, 0, 100};
  CHECK(error_magnification(ptrs, 609.6) == 5);
  // Errors already visible: not magnified.
  CHECK(error_magnification(ptrs, 20) == 1);
}

TEST_CASE("report: RMSE vs distance has one panel per sensor with several y ticks and a legend") {
  const auto dir = std::filesystem::temp_directory_path() / "swarmloc-report-rmse-test";
  std::filesystem::remove_all(dir);
  REQUIRE(stationary_report().write(dir).ok());
  const std::string svg = slurp(dir / "rmse_trial-1.svg");
  CHECK_THAT(svg, Catch::Contains("(a) S1"));
  CHECK_THAT(svg, Catch::Contains("(b) S2"));
  for (const char* tick : {">0<", ">50<", ">100<", ">150<", ">200<"})
    CHECK_THAT(svg, Catch::Contains(tick));
  const auto legend = svg.find("<g class=\"legend\">");
  REQUIRE(legend != std::string::npos);
  CHECK(svg.find(">S1 alone<", legend) != std::string::npos);
  CHECK(svg.find(">collaborative (both sensors)<", legend) != std::string::npos);
  CHECK(svg.find(">0.25, 0.5, 0.75, 1 % of distance<", legend) != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("report: an outlier gets its own legend rows and the figure widens to hold them") {
  const auto dir = std::filesystem::temp_directory_path() / "swarmloc-report-outlier-test";
  std::filesystem::remove_all(dir);
  Report rep = stationary_report();
  const std::string long_name = "collaborative-with-a-long-estimator-name";
  const Eigen::Vector2d truth{662.6, -251.8};
  rep.add(EstimateRecord{"trial-1",
                         "x0y0",
                         long_name,
                         "L1",
                         0,
                         truth,
                         truth + Eigen::Vector2d{900, 0},
                         {},
                         {},
                         {25, 0, 0, 16},
                         1000});
  REQUIRE(rep.write(dir).ok());
  const std::string svg = slurp(dir / "estimates_trial-1.svg");
  CHECK_THAT(svg, Catch::Contains(">outlier (error &gt; 304.8 mm), not magnified<") ||
                      Catch::Contains(">outlier (error > 304.8 mm), not magnified<"));
  CHECK_THAT(svg, Catch::Contains(">from an outlier to its true position<"));
  // The legend row of the long name fits: the figure is wider than the default 1145 px.
  const auto at = svg.find("width=\"");
  REQUIRE(at != std::string::npos);
  CHECK(std::stoi(svg.substr(at + 7)) > 1145);
  std::filesystem::remove_all(dir);
}
