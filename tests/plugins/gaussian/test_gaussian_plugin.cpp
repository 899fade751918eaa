#include <catch2/catch.hpp>

#include <stdlib.h>

#include "swarmloc/plugin_host/plugin.hpp"
#include "swarmloc/plugin_host/problem_json.hpp"
#include "thesis_tables.hpp"

using namespace swarmloc;
using namespace swarmloc::plugin_host;

namespace {
const std::vector<std::filesystem::path> kDirs{SWARMLOC_PLUGIN_BUILD_DIR};

estimation::Problem table_5_4_problem(const thesis::InterCalibrationRow& r) {
  estimation::Problem p;
  geometry::PoseGaussian s1;
  s1.mean = {r.s1_x, r.s1_y, r.s1_phi};
  p.units.push_back({"S1", s1});
  p.units.push_back({"S2", std::nullopt});
  p.measurements.push_back(
      {0, 1, r.rho_12, r.theta_12, thesis::kSigmaRho12, thesis::kSigmaTheta, 0});
  p.measurements.push_back(
      {1, 0, r.rho_21, r.theta_21, thesis::sigma_rho_21(r), thesis::kSigmaTheta, 0});
  return p;
}
}  // namespace

TEST_CASE("the gaussian plugin loads by name and reproduces Table 5.4 N=1") {
  auto est = Estimator::open("gaussian", "{}", kDirs);
  REQUIRE(est.ok());
  CHECK(est->name() == "gaussian");
  for (const auto& r : thesis::kRows) {
    INFO("trial " << r.trial);
    auto sol = est->solve(table_5_4_problem(r));
    REQUIRE(sol.ok());
    const auto& s2 = sol->units[1];
    REQUIRE(s2.resolution == estimation::Resolution::full_pose);
    CHECK(s2.pose.mean.x_mm == Approx(r.u).margin(thesis::position_tolerance_mm(r)));
    CHECK(s2.pose.mean.y_mm == Approx(r.v).margin(thesis::position_tolerance_mm(r)));
    CHECK(geometry::angle_diff(s2.pose.mean.phi_rad, r.phi) ==
          Approx(0.0).margin(thesis::kPhiTolerance));
    // eq. 4.52 with an exact Sensor 1: σθ<1,2>² + σθ<2,1>².
    CHECK(s2.pose.cov(2, 2) == Approx(2 * thesis::kSigmaTheta * thesis::kSigmaTheta));
  }
}

TEST_CASE("the gaussian plugin rejects unknown or mistyped params at create") {
  auto a = Estimator::open("gaussian", R"({"refine": true})", kDirs);
  REQUIRE_FALSE(a.ok());
  CHECK_THAT(a.error().message, Catch::Contains("params.refine: unknown parameter"));
  CHECK_THAT(a.error().message, Catch::Contains("libswarmloc_estimator_gaussian.so"));
  auto b = Estimator::open("gaussian", R"({"refine_within_wave": 1})", kDirs);
  REQUIRE_FALSE(b.ok());
  CHECK_THAT(b.error().message, Catch::Contains("must be true or false"));
  auto c = Estimator::open("gaussian", "[]", kDirs);
  REQUIRE_FALSE(c.ok());
  CHECK_THAT(c.error().message, Catch::Contains("must be a JSON object"));
  CHECK(Estimator::open("gaussian", R"({"refine_within_wave": false})", kDirs).ok());
}

TEST_CASE("a position-only unit comes back through the ABI with a 2x2 covariance") {
  estimation::Problem p;
  geometry::PoseGaussian s1;
  s1.mean = {0.0, 0.0, 0.0};
  p.units.push_back({"S1", s1});
  p.units.push_back({"S2", std::nullopt});
  p.units.push_back({"S3", std::nullopt});
  p.measurements.push_back({0, 1, 1000.0, 0.5, 10.0, 0.002, 0});
  auto est = Estimator::open("gaussian", "{}", kDirs);
  REQUIRE(est.ok());
  auto sol = est->solve(p);
  REQUIRE(sol.ok());
  CHECK(sol->units[1].resolution == estimation::Resolution::position_only);
  CHECK(sol->units[1].pose.cov(0, 0) > 0.0);
  CHECK(sol->units[1].pose.cov(2, 2) == 0.0);
  CHECK(sol->units[2].resolution == estimation::Resolution::unresolved);
  const auto j = solution_to_json(est->name(), p, *sol);
  CHECK(j["unresolved"] == nlohmann::json::array({"S3"}));
}

TEST_CASE("a third-party plugin built against the header alone loads from SWARMLOC_PLUGIN_PATH") {
  setenv("SWARMLOC_PLUGIN_PATH", SWARMLOC_EXAMPLE_PLUGIN_DIR, 1);
  auto est = Estimator::open("example", R"({"inflate":4})");
  unsetenv("SWARMLOC_PLUGIN_PATH");
  REQUIRE(est.ok());
  CHECK(est->name() == "example");
  auto p = table_5_4_problem(thesis::kRows[0]);
  auto sol = est->solve(p);
  REQUIRE(sol.ok());
  REQUIRE(sol->units[1].resolution == estimation::Resolution::position_only);
  const auto x = geometry::polar_to_world(
      {thesis::kRows[0].s1_x, thesis::kRows[0].s1_y, thesis::kRows[0].s1_phi},
      {thesis::kRows[0].rho_12, thesis::kRows[0].theta_12});
  CHECK(sol->units[1].pose.mean.x_mm == Approx(x.x()));
  CHECK(sol->units[1].pose.mean.y_mm == Approx(x.y()));
  // Its create errors come through the loader like any plugin's.
  setenv("SWARMLOC_PLUGIN_PATH", SWARMLOC_EXAMPLE_PLUGIN_DIR, 1);
  auto bad = Estimator::open("example", R"({"inflate":-1})");
  unsetenv("SWARMLOC_PLUGIN_PATH");
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("params.inflate: must be > 0"));
}
