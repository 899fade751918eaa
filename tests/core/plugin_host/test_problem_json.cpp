#include <catch2/catch.hpp>

#include <limits>
#include <string>

#include "swarmloc/estimation/validate.hpp"
#include "swarmloc/plugin_host/problem_json.hpp"

using namespace swarmloc;
using namespace swarmloc::plugin_host;
using nlohmann::json;

namespace {
// The example problem of docs/estimation.md.
const char* kExample = R"({ "units": [
    {"id": "S1", "pose": {"x": 0, "y": 0, "phi": 0}, "cov": [[0,0,0],[0,0,0],[0,0,0]]},
    {"id": "S2"} ],
  "landmarks": [ {"id": "L1"} ],
  "measurements": [
    {"from": "S1", "to": "S2", "rho": 2558.4, "theta": -2.3623,
     "sigma_rho": 10.0, "sigma_theta": 0.002} ] })";

std::string error_of(const json& j) {
  auto r = problem_from_json(j);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == hal::ErrorKind::invalid_argument);
  return r.error().message;
}
}  // namespace

TEST_CASE("the documented example problem parses") {
  auto p = parse_problem(kExample);
  REQUIRE(p.ok());
  REQUIRE(p->units.size() == 2);
  CHECK(p->units[0].pose.has_value());
  CHECK_FALSE(p->units[1].pose.has_value());
  REQUIRE(p->landmarks.size() == 1);
  CHECK(p->node_id(2) == "L1");
  REQUIRE(p->measurements.size() == 1);
  const auto& m = p->measurements[0];
  CHECK(m.from == 0);
  CHECK(m.to == 1);
  CHECK(m.rho_mm == 2558.4);
  CHECK(m.theta_rad == -2.3623);
  CHECK(m.sigma_rho_mm == 10.0);
}

TEST_CASE("problem_to_json round-trips") {
  auto p = parse_problem(kExample);
  REQUIRE(p.ok());
  auto again = problem_from_json(problem_to_json(*p));
  REQUIRE(again.ok());
  CHECK(again->measurements[0].theta_rad == p->measurements[0].theta_rad);
  CHECK(again->units[0].id == "S1");
}

TEST_CASE("bad problems are rejected naming the field") {
  const json base = json::parse(kExample);
  CHECK_THAT(parse_problem("{not json").error().message, Catch::Contains("not valid JSON"));
  CHECK_THAT(error_of(json::array()), Catch::Contains("problem: must be a JSON object"));
  {
    json j = base;
    j.erase("units");
    CHECK(error_of(j) == "units: missing (an array is required)");
  }
  {
    json j = base;
    j["measurements"][0].erase("sigma_rho");
    CHECK(error_of(j) == "measurements[0].sigma_rho: missing");
  }
  {
    json j = base;
    j["measurements"][0]["sigma_theta"] = 0.0;
    CHECK(error_of(j) == "measurements[0].sigma_theta: must be > 0, got 0");
  }
  {
    json j = base;
    j["measurements"][0]["sigma_rho"] = -1.0;
    CHECK_THAT(error_of(j), Catch::Contains("measurements[0].sigma_rho: must be > 0"));
  }
  {
    json j = base;
    j["measurements"][0]["to"] = "S9";
    CHECK(error_of(j) == "measurements[0].to: unknown id 'S9'");
  }
  {
    json j = base;
    j["measurements"][0]["from"] = "L1";
    CHECK_THAT(error_of(j), Catch::Contains("measurements[0].from: 'L1' is a landmark"));
  }
  {
    json j = base;
    j["units"][1]["id"] = "S1";
    CHECK(error_of(j) == "units[1].id: duplicate id 'S1'");
  }
  {
    json j = base;
    j["landmarks"][0]["id"] = "S2";
    CHECK(error_of(j) == "landmarks[0].id: duplicate id 'S2'");
  }
  {
    json j = base;
    j["measurements"][0]["theta"] = "north";
    CHECK(error_of(j) == "measurements[0].theta: must be a number, got string");
  }
  {
    json j = base;
    j["units"][0]["pose"].erase("phi");
    CHECK(error_of(j) == "units[0].pose.phi: missing");
  }
  {
    json j = base;
    j["units"][0]["cov"][0][1] = 1.0;
    CHECK(error_of(j) == "units[0].cov: must be symmetric positive semi-definite");
  }
  {
    json j = base;
    j["units"][1]["cov"] = base["units"][0]["cov"];
    CHECK_THAT(error_of(j), Catch::Contains("units[1].cov: given without a pose"));
  }
  {
    json j = base;
    j["measurements"][0]["sigma_rh0"] = 1.0;
    CHECK_THAT(error_of(j), Catch::Contains("measurements[0].sigma_rh0: unknown key"));
  }
  {
    json j = base;
    j["measurements"][0]["to"] = "S1";
    CHECK_THAT(error_of(j), Catch::Contains("measurements[0].to: a unit cannot measure itself"));
  }
}

TEST_CASE("non-finite numbers are rejected") {
  // JSON has no NaN or Infinity literals; an overflowing literal is caught by the parser ...
  std::string text = kExample;
  text.replace(text.find("2558.4"), 6, "1e999");
  auto r = parse_problem(text);
  REQUIRE_FALSE(r.ok());
  CHECK_THAT(r.error().message, Catch::Contains("problem: non-finite number"));
  CHECK_THAT(r.error().message, Catch::Contains("1e999"));
  // ... and a document built in memory is checked field by field.
  json j = json::parse(kExample);
  j["measurements"][0]["rho"] = std::numeric_limits<double>::infinity();
  CHECK(error_of(j) == "measurements[0].rho: must be a finite number");
  j = json::parse(kExample);
  j["units"][0]["pose"]["x"] = std::numeric_limits<double>::quiet_NaN();
  CHECK(error_of(j) == "units[0].pose.x: must be a finite number");
}

TEST_CASE("measurement bearings of exactly plus or minus pi are accepted and wrapped") {
  json j = json::parse(kExample);
  j["measurements"][0]["theta"] = geometry::kPi;
  auto p = problem_from_json(j);
  REQUIRE(p.ok());
  CHECK(std::abs(p->measurements[0].theta_rad) == Approx(geometry::kPi));
  j["measurements"][0]["theta"] = -geometry::kPi;
  CHECK(problem_from_json(j).ok());
}

TEST_CASE("values in the wrong unit are rejected naming the field and the likely mistake") {
  json j = json::parse(kExample);
  auto with = [&](const char* key, double v) {
    json k = j;
    k["measurements"][0][key] = v;
    return error_of(k);
  };
  CHECK_THAT(with("theta", 4.0),
             Catch::StartsWith("measurements[0].theta: 4 is outside [-pi, pi]"));
  CHECK_THAT(with("theta", 57.3), Catch::Contains("degrees? (57.3 degrees would be 1.0001 rad)"));
  CHECK_THAT(with("theta", -135.0), Catch::Contains("degrees?"));
  CHECK_THAT(with("rho", 2.5584),
             Catch::StartsWith("measurements[0].rho: 2.5584 mm is below 10 mm"));
  CHECK_THAT(with("rho", 2.5584), Catch::Contains("metres? (2.5584 m would be 2558.4 mm)"));
  CHECK_THAT(with("rho", 2.5e6),
             Catch::StartsWith("measurements[0].rho: 2.5e+06 mm is beyond 100 m"));
  CHECK_THAT(with("sigma_rho", 0.025),
             Catch::StartsWith("measurements[0].sigma_rho: 0.025 mm is below 0.1 mm"));
  CHECK_THAT(with("sigma_rho", 0.025), Catch::Contains("metres? (0.025 m would be 25 mm)"));
  CHECK_THAT(with("sigma_theta", 2.0),
             Catch::StartsWith("measurements[0].sigma_theta: 2 rad is 1 rad or more"));
  CHECK_THAT(with("sigma_theta", 2.0), Catch::Contains("degrees?"));
  // The bounds themselves are fine.
  json k = j;
  k["measurements"][0]["rho"] = 10.0;
  k["measurements"][0]["sigma_rho"] = 0.1;
  k["measurements"][0]["sigma_theta"] = 0.99;
  CHECK(problem_from_json(k).ok());
  // A second measurement is named by its index.
  k["measurements"].push_back(j["measurements"][0]);
  k["measurements"][1]["theta"] = 90.0;
  CHECK_THAT(error_of(k), Catch::StartsWith("measurements[1].theta:"));
}

TEST_CASE("the solution JSON follows the contract") {
  auto p = parse_problem(kExample);
  REQUIRE(p.ok());
  estimation::Solution s;
  s.units.resize(2);
  s.landmarks.resize(1);
  s.units[0].resolution = estimation::Resolution::full_pose;
  s.units[0].pose.mean = {1.0, 2.0, 0.5};
  s.units[1].resolution = estimation::Resolution::position_only;
  s.units[1].pose.mean = {3.0, 4.0, 0.0};
  s.units[1].pose.cov = Eigen::Matrix3d::Identity();
  const auto j = solution_to_json("gaussian", *p, s);
  CHECK(j["estimator"] == "gaussian");
  REQUIRE(j["units"].size() == 2);
  CHECK(j["units"][0]["pose"]["phi"] == 0.5);
  CHECK(j["units"][0]["cov"].size() == 3);
  CHECK_FALSE(j["units"][1]["pose"].contains("phi"));
  CHECK(j["units"][1]["cov"].size() == 2);
  CHECK(j["units"][1]["cov"][0].size() == 2);
  CHECK(j["landmarks"].empty());
  CHECK(j["unresolved"] == json::array({"L1"}));
}

TEST_CASE("a problem beyond the size limit is refused before its elements are read") {
  json units = json::array();
  for (std::size_t i = 0; i <= estimation::kMaxNodes; ++i) units.push_back(json::object());
  // The elements are not even objects with an id: the size is checked first.
  CHECK_THAT(error_of({{"units", units}, {"measurements", json::array()}}),
             Catch::Contains("10001 units and landmarks, more than the 10000"));
  json ms = json::array();
  for (std::size_t i = 0; i <= estimation::kMaxMeasurements; ++i) ms.push_back(0);
  CHECK_THAT(error_of({{"units", json::array()}, {"measurements", ms}}),
             Catch::Contains("100001 measurements, more than the 100000"));
  // The text itself: more than kMaxProblemBytes is refused unparsed.
  auto big = parse_problem(std::string(kMaxProblemBytes + 1, ' '));
  REQUIRE_FALSE(big.ok());
  CHECK_THAT(big.error().message, Catch::Contains("more than the 64 MiB"));
}
