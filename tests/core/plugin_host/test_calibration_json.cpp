#include <catch2/catch.hpp>

#include "swarmloc/plugin_host/calibration_json.hpp"

using namespace swarmloc;
using namespace swarmloc::plugin_host;
using nlohmann::json;

namespace {
json base() {
  return json::parse(R"({"initial": {"x": -100, "y": -100, "phi": 0},
    "sigma_rho": 25.0, "sigma_theta": 0.002,
    "points": [{"landmark": {"x": 518.0, "y": -1319.2}, "rho": 1341.7, "theta": -1.1585},
               {"landmark": {"x": 518.0, "y": -709.6}, "rho": 1010.2, "theta": 7.0,
                "sigma_rho": 30.0}]})");
}
std::string error_of(const json& j) {
  auto r = parse_calibration_input(j.dump());
  REQUIRE_FALSE(r.ok());
  return r.error().message;
}
}  // namespace

TEST_CASE("calibration input parses with per-point sigma overriding the defaults") {
  auto in = parse_calibration_input(base().dump());
  REQUIRE(in.ok());
  CHECK(in->initial.x_mm == -100.0);
  REQUIRE(in->points.size() == 2);
  CHECK(in->points[0].z.sigma_rho_mm == 25.0);
  CHECK(in->points[1].z.sigma_rho_mm == 30.0);
  CHECK(in->points[1].z.theta_rad == 7.0);  // as given: the solver wraps its residuals
  CHECK(in->options.max_iterations == 100);
}

TEST_CASE("bad calibration input names the field") {
  auto j = base();
  j.erase("initial");
  CHECK_THAT(error_of(j), Catch::Contains("initial: missing"));
  j = base();
  j["points"][1]["rho"] = -3.0;
  CHECK(error_of(j) == "points[1].rho: must be > 0, got -3");
  j = base();
  j["points"][0]["landmark"].erase("y");
  CHECK(error_of(j) == "points[0].landmark.y: missing");
  j = base();
  j["max_iterations"] = 0;
  CHECK_THAT(error_of(j), Catch::Contains("max_iterations: must be an integer"));
  j = base();
  j["points"][0]["rh0"] = 1;
  CHECK(error_of(j) == "points[0].rh0: unknown key");
  CHECK_THAT(parse_calibration_input("[").error().message, Catch::Contains("not valid JSON"));
}

TEST_CASE("the calibration result JSON carries pose, covariance, sigma and residuals") {
  estimation::CalibrationResult r;
  r.pose.mean = {1.0, 2.0, 0.1};
  r.pose.cov = Eigen::Vector3d(4.0, 9.0, 1e-6).asDiagonal();
  r.iterations = 3;
  r.cost = 1.5;
  r.residuals = {{0.5, 0.001}, {-0.5, -0.001}};
  const auto j = calibration_result_to_json(r);
  CHECK(j["pose"]["phi"] == 0.1);
  CHECK(j["sigma"]["y"] == 3.0);
  CHECK(j["cov"][1][1] == 9.0);
  CHECK(j["dof"] == 1);
  CHECK(j["residuals"][1]["rho"] == -0.5);
}
