// `swarmloc camera latency` on a simulated unit: the offset the simulator's camera was given is
// what the head sweeps recover, and --write edits unit.yaml without losing its comments.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "process.hpp"

#include <sys/wait.h>
#include <unistd.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

using swarmloc::test::run_swarmloc;

std::string read(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}

// fig-3.1 with S1's camera 40 ms late after its exposure ends, and S1's unit.yaml pointing at it.
std::filesystem::path unit_dir(const std::string& name) {
  const std::filesystem::path src(SWARMLOC_SOURCE_DIR);
  auto d = std::filesystem::temp_directory_path() /
           ("swarmloc-test-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  std::ofstream(d / "world.yaml") << replaced(
      read(src / "scenarios/fig-3.1.yaml"), "{id: S1, known: true,",
      "{id: S1, camera_latency_ms: 40, camera_latency_jitter_ms: 2, known: true,");
  std::ofstream(d / "unit.yaml") << replaced(
      read(src / "configs/unit-S1.yaml"), "sim: {scenario: fig-3.1, seed: 1}",
      "sim: {scenario: " + (d / "world.yaml").string() + ", seed: 1}");
  return d;
}

}  // namespace

TEST_CASE(
    "camera latency recovers the simulated camera's stamp offset and writes it into unit.yaml") {
  const auto d = unit_dir("latency");
  const auto r = run_swarmloc("camera latency --config " + (d / "unit.yaml").string() +
                              " --sweeps 1 --write --json");
  INFO(r.out);
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out);
  // The stamp is the first payload: exposure/2 (10 ms exposure) + the camera's 40 ms.
  CHECK(j["latency_ms"].get<double>() == Approx(45.0).margin(2.0));
  CHECK(j["sigma_ms"].get<double>() < 2.0);
  CHECK(j["target"] == "S2");
  const std::string written = read(d / "unit.yaml");
  CHECK_THAT(written, Catch::StartsWith("# Sensor unit S1 of the thesis"));  // comments kept
  CHECK_THAT(written, Catch::Contains("camera: {endpoint: \"sim:\", width: 1920, height: 1080, "
                                      "exposure_ms: 10, latency_ms: 4"));
  CHECK_THAT(written, Catch::Contains("targets:\n  - {id: S2}"));  // the order of the keys too
  // A unit that reads the written file gets the calibrated offset (the key parses).
  const auto again = run_swarmloc("camera latency --config " + (d / "unit.yaml").string() +
                                  " --sweeps 1 --speeds 30 --json");
  INFO(again.out);
  CHECK(again.code == 0);
  std::filesystem::remove_all(d);
}

TEST_CASE("camera latency refuses a landmark that is not in view, naming it") {
  const auto d = unit_dir("latency-view");
  // S3 is 40 degrees off S1's head: outside the 60 degree field of view.
  const auto r =
      run_swarmloc("camera latency --config " + (d / "unit.yaml").string() + " --target S3");
  INFO(r.out);
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("target S3") && Catch::Contains("in view"));
  const auto bad =
      run_swarmloc("camera latency --config " + (d / "unit.yaml").string() + " --target S9");
  CHECK(bad.code == 2);
  CHECK_THAT(bad.out, Catch::Contains("no target 'S9'"));
  std::filesystem::remove_all(d);
}
