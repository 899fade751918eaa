// `swarmloc sim|unit|base` as a user runs them: exit codes, --json metrics, errors naming keys.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "process.hpp"

#include <sys/wait.h>
#include <unistd.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

using swarmloc::test::run_swarmloc;

std::filesystem::path temp_dir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() /
           ("swarmloc-test-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace

TEST_CASE("swarmloc sim --json prints the scenario's metrics and writes the report") {
  const auto out = temp_dir("sim");
  const auto r = run_swarmloc(
      "sim --scenario thesis-5.3 --subsample 5 --max-measurements 4 --threads 1 --json --out " +
      out.string());
  INFO(r.out);
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["scenario"] == "thesis-5.3");
  CHECK(j["metrics"]["position_error_mm"].contains("trial-1"));
  CHECK(j["metrics"]["orientation_error_rad"].contains("trial-1"));
  CHECK(std::filesystem::exists(out / "report.json"));
  CHECK(std::filesystem::exists(out / "measurements.csv"));
  CHECK(std::filesystem::exists(out / "inter_calibration.txt"));
  std::filesystem::remove_all(out);
}

TEST_CASE(
    "swarmloc sim models separate machines by default and --ideal-deployment gives one clock") {
  const std::string run =
      "sim --scenario thesis-5.3 --subsample 5 --max-measurements 4 --threads 1 --json";
  const auto apart = run_swarmloc(run);
  const auto one = run_swarmloc(run + " --ideal-deployment");
  INFO(apart.out << one.out);
  REQUIRE(apart.code == 0);
  REQUIRE(one.code == 0);
  const auto a = nlohmann::json::parse(apart.out)["metrics"]["time_sync"];
  const auto o = nlohmann::json::parse(one.out)["metrics"]["time_sync"];
  CHECK(a["deployment"]["clock_offset_s"] == 21600.0);
  CHECK(a["deployment"]["latency_ms"] == 3.0);
  CHECK(a["samples"].get<double>() > 0);
  CHECK(a["error_max_ms"].get<double>() > 0.0);  // separate clocks: sync has something to do
  CHECK(o["deployment"]["clock_offset_s"] == 0.0);
  CHECK(o["error_max_ms"].get<double>() < 0.01);
}

TEST_CASE("swarmloc sim names an unknown scenario and exits 2") {
  const auto r = run_swarmloc("sim --scenario no-such-scenario");
  CHECK(r.code == 2);
  CHECK_THAT(r.out, Catch::Contains("no-such-scenario"));
}

TEST_CASE("swarmloc unit and base name the bad key of their config") {
  const auto dir = temp_dir("cfg");
  {
    std::ofstream f(dir / "unit.yaml");
    f << "unit: S1\nlidar: {rate_hz: lots}\ntargets: [{id: S2}]\n";
  }
  auto r = run_swarmloc("unit --config " + (dir / "unit.yaml").string());
  CHECK(r.code == 2);
  CHECK_THAT(r.out, Catch::Contains("unit.yaml:2: lidar.rate_hz"));
  {
    std::ofstream f(dir / "base.yaml");
    f << "units: [{id: S1, known: true}]\n";
  }
  r = run_swarmloc("base --config " + (dir / "base.yaml").string());
  CHECK(r.code == 2);
  CHECK_THAT(r.out, Catch::Contains("base.yaml:1: units[0].pose"));
  std::filesystem::remove_all(dir);
}
