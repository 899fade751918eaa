// `swarmloc replay` and `swarmloc compare` as a user runs them, on the checked-in log of a small
// simulated swarm (tests/data/swarm-small.log.jsonl): reports, the side-by-side table, figures,
// and the errors of a bad log or a bad option.
#include <unistd.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "process.hpp"

namespace fs = std::filesystem;
using swarmloc::test::run_swarmloc;

namespace {

const fs::path kLog = fs::path(SWARMLOC_SOURCE_DIR) / "tests/data/swarm-small.log.jsonl";

fs::path temp_dir(const std::string& name) {
  auto d =
      fs::temp_directory_path() / ("swarmloc-replay-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

TEST_CASE("swarmloc replay scores the checked-in log as sim does and writes the same report") {
  const auto out = temp_dir("report");
  const auto r = run_swarmloc("replay --json --log " + kLog.string() + " --out " + out.string(),
                              " 2>/dev/null");
  INFO(r.out);
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["scenario"] == "swarm-small");
  const auto& m = j["metrics"];
  CHECK(m["replay"]["plugin"] == "tracker");  // the log's own estimator and params
  CHECK(m["replay"]["params"]["reinit_after"] == 15);
  CHECK(m["replay"]["received"].get<int>() > 100);
  CHECK(m["replay"]["truncated"] == false);
  CHECK(m["estimates"].get<int>() > 10);
  CHECK(m["position_rmse_mm"].get<double>() > 0);
  CHECK(m["estimated_fraction"].get<double>() > 0);
  for (const char* f : {"report.json", "estimates.csv", "measurements.csv", "error_swarm.svg",
                        "error_swarm.png", "estimates_swarm.svg"})
    CHECK(fs::exists(out / f));
  // measurements.csv has each reading against the truth of the log.
  const std::string csv = read_all(out / "measurements.csv");
  CHECK(csv.find("true_rho") != std::string::npos);
  CHECK(std::count(csv.begin(), csv.end(), '\n') == m["replay"]["received"].get<int>() + 1);
  fs::remove_all(out);
}

TEST_CASE("swarmloc replay with another plugin and params runs the same measurements") {
  const auto r = run_swarmloc(
      "replay --json --log " + kLog.string() + " --plugin joint --params '{\"loss\": \"huber\"}'",
      " 2>/dev/null");
  INFO(r.out);
  REQUIRE(r.code == 0);
  const auto m = nlohmann::json::parse(r.out)["metrics"];
  CHECK(m["replay"]["plugin"] == "joint");
  CHECK(m["replay"]["params"]["loss"] == "huber");
  const auto own = nlohmann::json::parse(
      run_swarmloc("replay --json --log " + kLog.string(), " 2>/dev/null").out)["metrics"];
  CHECK(m["replay"]["received"] == own["replay"]["received"]);
  CHECK(m["position_rmse_mm"] != own["position_rmse_mm"]);
}

TEST_CASE("swarmloc compare puts estimators side by side in a table, JSON and a figure") {
  const auto out = temp_dir("compare");
  const auto r = run_swarmloc("compare --log " + kLog.string() +
                              " --plugin tracker --plugin gaussian --plugin tracker --params-for "
                              "'gaussian={\"refine_within_wave\": false}' --out " +
                              out.string());
  INFO(r.out);
  REQUIRE(r.code == 0);
  CHECK(r.out.find("NEES/dof [95% band]") != std::string::npos);
  CHECK(r.out.find("tracker#2") != std::string::npos);
  const auto j = nlohmann::json::parse(read_all(out / "compare.json"));
  REQUIRE(j["estimators"].size() == 3);
  CHECK(j["estimators"][0]["estimator"] == "tracker");
  CHECK(j["estimators"][1]["params"]["refine_within_wave"] == false);
  // The same plugin twice on the same log: the same numbers (replay is deterministic).
  CHECK(j["estimators"][0]["position_rmse_mm"] == j["estimators"][2]["position_rmse_mm"]);
  CHECK(j["estimators"][0]["position_rmse_mm"] != j["estimators"][1]["position_rmse_mm"]);
  for (const auto& e : j["estimators"]) {
    CHECK(e["nees_low"].get<double>() < 1.0);
    CHECK(e["nees_high"].get<double>() > 1.0);
    CHECK(e["solves"].get<int>() > 0);
  }
  CHECK(fs::exists(out / "compare.txt"));
  CHECK(fs::exists(out / "compare_error.svg"));
  CHECK(fs::exists(out / "compare_error.png"));
  fs::remove_all(out);
}

TEST_CASE(
    "swarmloc replay and compare score a smoother's smoothed answers beside its causal ones") {
  const auto out = temp_dir("smoothed");
  const auto r = run_swarmloc(
      "replay --json --log " + kLog.string() + " --plugin smoother --out " + out.string(),
      " 2>/dev/null");
  INFO(r.out);
  REQUIRE(r.code == 0);
  const auto m = nlohmann::json::parse(r.out)["metrics"];
  REQUIRE(m.contains("smoothed"));
  const auto& sm = m["smoothed"];
  CHECK(sm["estimates"].get<int>() >= 5);
  // One row per smoothed answer, in estimates.csv's columns.
  const std::string csv = read_all(out / "estimates_smoothed.csv");
  CHECK(csv.rfind("trial,group,estimator,target,t,", 0) == 0);
  CHECK(std::count(csv.begin(), csv.end(), '\n') == sm["estimates"].get<int>() + 1);
  fs::remove_all(out);
  // Each past instant again with the readings after it: closer than the answer at the time.
  CHECK(sm["median_error_mm"].get<double>() < m["median_error_mm"].get<double>());
  CHECK(sm["position_rmse_mm"].get<double>() < m["position_rmse_mm"].get<double>());
  // A unit known only by extrapolation at an instant has no smoothed answer there.
  CHECK(sm["estimated_fraction"].get<double>() > 0.8 * m["estimated_fraction"].get<double>());
  // An estimator without smoothed() has no such section.
  const auto t = nlohmann::json::parse(
      run_swarmloc("replay --json --log " + kLog.string(), " 2>/dev/null").out)["metrics"];
  CHECK_FALSE(t.contains("smoothed"));

  const auto c =
      run_swarmloc("compare --json --log " + kLog.string() + " --plugin tracker --plugin smoother",
                   " 2>/dev/null");
  REQUIRE(c.code == 0);
  const auto j = nlohmann::json::parse(c.out);
  CHECK_FALSE(j["estimators"][0].contains("smoothed"));
  REQUIRE(j["estimators"][1].contains("smoothed"));
  CHECK(j["estimators"][1]["smoothed"]["median_error_mm"] == sm["median_error_mm"]);
  const auto text =
      run_swarmloc("compare --log " + kLog.string() + " --plugin tracker --plugin smoother");
  CHECK(text.out.find("  smoothed") != std::string::npos);
}

TEST_CASE("swarmloc replay: a torn last record is reported, a bad record names its line") {
  const auto dir = temp_dir("bad");
  std::string text = read_all(kLog);
  std::ofstream(dir / "torn.jsonl", std::ios::binary) << text.substr(0, text.size() - 40);
  const auto torn =
      run_swarmloc("replay --json --log " + (dir / "torn.jsonl").string(), " 2>/dev/null");
  INFO(torn.out);
  REQUIRE(torn.code == 0);
  CHECK(nlohmann::json::parse(torn.out)["metrics"]["replay"]["truncated"] == true);

  const auto nl = text.find('\n', text.find('\n') + 1);  // after the second line
  std::ofstream(dir / "bad.jsonl", std::ios::binary)
      << text.substr(0, nl + 1) << "{\"type\":\"rx\",\"t_ns\":1}\n"
      << text.substr(nl + 1);
  const auto bad = run_swarmloc("replay --log " + (dir / "bad.jsonl").string());
  INFO(bad.out);
  CHECK(bad.code == 2);
  CHECK(bad.out.find("bad.jsonl:3: rx record: 'msg' must be an object") != std::string::npos);

  const auto none = run_swarmloc("replay --log " + (dir / "absent.jsonl").string());
  CHECK(none.code == 2);
  CHECK(none.out.find("absent.jsonl': no such file") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("swarmloc compare refuses a --params-for it cannot use, naming it") {
  const auto r = run_swarmloc("compare --log " + kLog.string() +
                              " --plugin tracker --plugin joint --params-for 'gaussian={}'");
  CHECK(r.code == 2);
  CHECK(r.out.find("'gaussian' is not one of the --plugin given") != std::string::npos);
  const auto s = run_swarmloc("compare --log " + kLog.string() +
                              " --plugin tracker --params-for 'tracker=[1]'");
  CHECK(s.code == 2);
  CHECK(s.out.find("the params must be a JSON object") != std::string::npos);
  const auto p = run_swarmloc("compare --log " + kLog.string() + " --plugin no_such_plugin");
  CHECK(p.code == 2);
}
