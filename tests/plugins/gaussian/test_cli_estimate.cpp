// `swarmloc estimate` and `swarmloc calibrate` end to end: the real executable, real files,
// stdin, exit codes and the one-line error on stderr.
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "swarmloc/plugin_host/problem_json.hpp"
#include "thesis_tables.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Run {
  int code = -1;
  std::string out;
  std::string err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path tmp(const std::string& name) {
  fs::create_directories(SWARMLOC_TEST_TMP);
  return fs::path(SWARMLOC_TEST_TMP) / name;
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

// Runs `env swarmloc args < stdin_file` and collects its output.
Run run(const std::string& args, const std::string& stdin_text = "", const std::string& env = "") {
  static int counter = 0;
  const auto tag = std::to_string(::getpid()) + "_" + std::to_string(counter++);
  const auto in = tmp("in_" + tag), out = tmp("out_" + tag), err = tmp("err_" + tag);
  write(in, stdin_text);
  const std::string cmd = env + " '" SWARMLOC_EXE "' " + args + " < '" + in.string() + "' > '" +
                          out.string() + "' 2> '" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  Run r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  fs::remove(in);
  fs::remove(out);
  fs::remove(err);
  return r;
}

const char* kExample = R"({ "units": [
    {"id": "S1", "pose": {"x": 2571.6, "y": 1079.4, "phi": -0.8113}},
    {"id": "S2"}, {"id": "S3"} ],
  "landmarks": [ {"id": "L1"} ],
  "measurements": [
    {"from": "S1", "to": "S2", "rho": 2558.4, "theta": -2.3623, "sigma_rho": 25.0, "sigma_theta": 0.002},
    {"from": "S2", "to": "S1", "rho": 2563.0, "theta": -0.3651, "sigma_rho": 17.39, "sigma_theta": 0.002},
    {"from": "S1", "to": "S3", "rho": 1000.0, "theta": 0.5, "sigma_rho": 25.0, "sigma_theta": 0.002}
  ] })";

int count_lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace

TEST_CASE("estimate reads a problem file and writes the contract JSON") {
  const auto f = tmp("problem.json");
  write(f, kExample);
  const auto r = run("estimate --plugin gaussian --input '" + f.string() + "'");
  REQUIRE(r.code == 0);
  const auto j = json::parse(r.out);
  CHECK(j["estimator"] == "gaussian");
  REQUIRE(j["units"].size() == 3);
  CHECK(j["units"][1]["id"] == "S2");
  CHECK(j["units"][1]["pose"]["x"].get<double>() == Approx(11.5).margin(0.5));
  CHECK(j["units"][1]["cov"].size() == 3);
  CHECK(j["units"][2]["id"] == "S3");  // measured by S1 only: x, y and a 2x2 cov
  CHECK_FALSE(j["units"][2]["pose"].contains("phi"));
  CHECK(j["units"][2]["cov"].size() == 2);
  CHECK(j["landmarks"].empty());
  CHECK(j["unresolved"] == json::array({"L1"}));
}

TEST_CASE("estimate reads stdin and defaults to the gaussian plugin") {
  const auto r = run("estimate --compact", kExample);
  REQUIRE(r.code == 0);
  CHECK(count_lines(r.out) == 1);
  CHECK(json::parse(r.out)["estimator"] == "gaussian");
  const auto t = run("estimate --text", kExample);
  REQUIRE(t.code == 0);
  CHECK_THAT(t.out, Catch::Contains("unit S2"));
  CHECK_THAT(t.out, Catch::Contains("(unobservable)"));
}

TEST_CASE("estimate rejects bad input with one stderr line naming the field") {
  json j = json::parse(kExample);
  j["measurements"][1].erase("sigma_rho");
  auto r = run("estimate", j.dump());
  CHECK(r.code != 0);
  CHECK(r.out.empty());
  CHECK(count_lines(r.err) == 1);
  CHECK_THAT(r.err, Catch::Contains("measurements[1].sigma_rho: missing"));

  j = json::parse(kExample);
  j["measurements"][0]["sigma_theta"] = -0.1;
  r = run("estimate", j.dump());
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("measurements[0].sigma_theta: must be > 0"));

  j = json::parse(kExample);
  j["measurements"][0]["to"] = "S7";
  r = run("estimate", j.dump());
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("measurements[0].to: unknown id 'S7'"));

  j = json::parse(kExample);
  j["units"][2]["id"] = "S2";
  r = run("estimate", j.dump());
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("units[2].id: duplicate id 'S2'"));

  r = run(
      "estimate",
      R"({"units": [{"id": "S1", "pose": {"x": 1e400, "y": 0, "phi": 0}}], "measurements": []})");
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("non-finite"));

  r = run("estimate", "this is not json");
  CHECK(r.code != 0);
  CHECK(count_lines(r.err) == 1);
  CHECK_THAT(r.err, Catch::Contains("not valid JSON"));
}

TEST_CASE("estimate names the plugin file and the search path when a plugin is missing") {
  const auto r = run("estimate --plugin does_not_exist", kExample);
  CHECK(r.code == 2);  // a plugin that cannot be found is a usage error in every command
  CHECK_THAT(r.err, Catch::Contains("libswarmloc_estimator_does_not_exist.so"));
  CHECK_THAT(r.err, Catch::Contains("SWARMLOC_PLUGIN_PATH"));
  const auto p = run("estimate --params '{\"nope\": 1}'", kExample);
  CHECK(p.code != 0);
  CHECK_THAT(p.err, Catch::Contains("params.nope"));
}

TEST_CASE("estimate selects the plugin from the base-station config and --plugin overrides it") {
  const auto cfg = tmp("base.yaml");
  write(cfg, "estimator:\n  plugin: example\n  params: {inflate: 2}\n");
  const std::string env = "SWARMLOC_PLUGIN_PATH='" SWARMLOC_EXAMPLE_PLUGIN_DIR "'";
  auto r = run("estimate --compact --config '" + cfg.string() + "'", kExample, env);
  REQUIRE(r.code == 0);
  CHECK(json::parse(r.out)["estimator"] == "example");
  r = run("estimate --compact --plugin gaussian --params '{}' --config '" + cfg.string() + "'",
          kExample, env);
  REQUIRE(r.code == 0);
  CHECK(json::parse(r.out)["estimator"] == "gaussian");
  write(cfg, "estimator:\n  plugin: [a, b]\n");
  r = run("estimate --config '" + cfg.string() + "'", kExample);
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("estimator.plugin"));
}

TEST_CASE("estimate reproduces Table 5.4 row 3 from the corrected Table 5.2 pose") {
  const auto& row = thesis::kRows[2];
  json p{{"units",
          {{{"id", "S1"}, {"pose", {{"x", row.s1_x}, {"y", row.s1_y}, {"phi", row.s1_phi}}}},
           {{"id", "S2"}}}},
         {"measurements",
          {{{"from", "S1"},
            {"to", "S2"},
            {"rho", row.rho_12},
            {"theta", row.theta_12},
            {"sigma_rho", thesis::kSigmaRho12},
            {"sigma_theta", thesis::kSigmaTheta}},
           {{"from", "S2"},
            {"to", "S1"},
            {"rho", row.rho_21},
            {"theta", row.theta_21},
            {"sigma_rho", thesis::sigma_rho_21(row)},
            {"sigma_theta", thesis::kSigmaTheta}}}}};
  const auto r = run("estimate", p.dump());
  REQUIRE(r.code == 0);
  const auto s2 = json::parse(r.out)["units"][1]["pose"];
  CHECK(s2["x"].get<double>() == Approx(row.u).margin(thesis::position_tolerance_mm(row)));
  CHECK(s2["y"].get<double>() == Approx(row.v).margin(thesis::position_tolerance_mm(row)));
  CHECK(s2["phi"].get<double>() == Approx(row.phi).margin(thesis::kPhiTolerance));
}

TEST_CASE("calibrate solves a layout and reports pose, covariance and residuals") {
  // Noise-free readings of Table 5.1 trial 2's Sensor 1 to a landmark on the tile grid.
  const double u = -92.5, v = -96.4, phi = -0.0100;
  json pts = json::array();
  for (int i = 1; i <= 4; ++i)
    for (int k = -2; k <= 2; ++k) {
      const double x = u + 609.6 * i, y = v + 609.6 * k;
      pts.push_back({{"landmark", {{"x", x}, {"y", y}}},
                     {"rho", std::hypot(x - u, y - v)},
                     {"theta", std::atan2(y - v, x - u) - phi}});
    }
  json in{{"initial", {{"x", -100}, {"y", -100}, {"phi", 0}}},
          {"sigma_rho", 25.0},
          {"sigma_theta", 0.002},
          {"points", pts}};
  const auto f = tmp("calib.json");
  write(f, in.dump());
  auto r = run("calibrate --json --input '" + f.string() + "'");
  REQUIRE(r.code == 0);
  const auto j = json::parse(r.out);
  CHECK(j["pose"]["x"].get<double>() == Approx(u).margin(1e-4));
  CHECK(j["pose"]["phi"].get<double>() == Approx(phi).margin(1e-8));
  CHECK(j["residuals"].size() == 20);
  CHECK(j["dof"] == 37);
  CHECK(j["sigma"]["x"].get<double>() > 0.0);
  auto t = run("calibrate --input '" + f.string() + "'");
  REQUIRE(t.code == 0);
  CHECK_THAT(t.out, Catch::Contains("converged"));

  in["points"][4].erase("landmark");
  write(f, in.dump());
  r = run("calibrate --input '" + f.string() + "'");
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("points[4].landmark: missing"));
  in.erase("sigma_rho");
  in["points"] = json::array({pts[0], pts[1]});
  write(f, in.dump());
  r = run("calibrate --input '" + f.string() + "'");
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("points[0].sigma_rho: missing (and no top-level default)"));
}
