// The JSON every `swarmloc --json` command and report.json write, as docs/cli.md "JSON
// conventions" promises: counts as integers, no float noise, the error's own kind, and a
// report.json that reproduces its run.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "process.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {

using nlohmann::json;

// `swarmloc ARGS` with stderr dropped (progress and logs are not part of the JSON contract).
using Output = swarmloc::test::Run;
Output run_quiet(const std::string& args) {
  return swarmloc::test::run_swarmloc(args, " 2>/dev/null");
}

json parse(const Output& r) {
  INFO(r.out);
  return json::parse(r.out);
}

// One compact object per line (streaming commands).
std::vector<json> parse_lines(const Output& r) {
  std::vector<json> out;
  std::istringstream in(r.out);
  for (std::string l; std::getline(in, l);)
    if (!l.empty()) out.push_back(json::parse(l));
  return out;
}

// Every number in `j` whose text carries float noise: more than 9 significant digits.
void noisy_numbers(const json& j, const std::string& path, std::vector<std::string>& out) {
  if (j.is_number_float()) {
    const double v = j.get<double>();
    std::array<char, 40> buf{};
    std::snprintf(buf.data(), buf.size(), "%.9g", v);
    if (std::strtod(buf.data(), nullptr) != v) out.push_back(path + " = " + j.dump());
  } else if (j.is_object()) {
    for (const auto& [k, v] : j.items()) noisy_numbers(v, path + "." + k, out);
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i)
      noisy_numbers(j[i], path + "[" + std::to_string(i) + "]", out);
  }
}

void check_no_noise(const json& j) {
  std::vector<std::string> noisy;
  noisy_numbers(j, "", noisy);
  std::string all;
  for (const auto& n : noisy) all += n + "\n";
  INFO(all);
  CHECK(noisy.empty());
}

void check_integers(const json& j, std::initializer_list<const char*> keys) {
  for (const char* k : keys) {
    INFO(k << " = " << j.value(k, json()).dump());
    REQUIRE(j.contains(k));
    CHECK(j[k].is_number_integer());
  }
}

std::filesystem::path temp_dir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() /
           ("swarmloc-json-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

std::string slurp(const std::filesystem::path& f) {
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const std::string kQuickSim =
    "sim --scenario thesis-5.3 --subsample 5 --max-measurements 4 --threads 1";

}  // namespace

TEST_CASE("report.json counts are JSON integers and its numbers carry no float noise") {
  const auto out = temp_dir("report");
  const auto r = run_quiet(kQuickSim + " --out " + out.string());
  REQUIRE(r.code == 0);
  const auto j = json::parse(slurp(out / "report.json"));
  CHECK(j["schema_version"].is_number_integer());
  const auto& m = j["metrics"];
  check_integers(m, {"measurements", "frames", "duplicates", "missing"});
  check_integers(m["time_sync"], {"samples", "measurements_unsynced", "retransmitted"});
  CHECK(m["measurements"].get<long long>() > 0);
  CHECK(m["simulated_s"].is_number_float());
  // A value that happens to be whole keeps its fraction: a reader's type does not change.
  CHECK(m["time_sync"]["deployment"]["clock_offset_s"].is_number_float());
  check_no_noise(j);
  std::filesystem::remove_all(out);
}

TEST_CASE("report.json names what reproduces it: version, commit, scenario, seed, estimator") {
  const auto out = temp_dir("provenance");
  const auto r = run_quiet(kQuickSim + " --seed 7 --out " + out.string());
  REQUIRE(r.code == 0);
  const auto j = json::parse(slurp(out / "report.json"));
  CHECK(j["schema_version"] == 2);
  CHECK(j["scenario"] == "thesis-5.3");
  const auto& p = j["provenance"];
  INFO(p.dump(2));
  CHECK_FALSE(p["swarmloc_version"].get<std::string>().empty());
  CHECK(std::regex_match(p["git_commit"].get<std::string>(),
                         std::regex("unknown|[0-9a-f]{40}(-dirty)?")));
  CHECK(p["seed"] == 7);
  CHECK(p["seed"].is_number_integer());
  CHECK(p["plugin"] == "gaussian");
  CHECK(p["params"].is_object());
  CHECK(p["subsample"] == 5);
  CHECK(p["max_measurements"] == 4);
  CHECK(p["deployment"] == "scenario");
  CHECK_THAT(p["scenario_yaml"].get<std::string>(), Catch::Contains("experiment"));
  CHECK_THAT(p["command"].get<std::string>(), Catch::StartsWith("swarmloc sim --scenario "));

  // The command the report names gives the same metrics (wall time aside).
  const auto again = temp_dir("provenance-again");
  const std::string command =
      p["command"].get<std::string>().substr(std::string("swarmloc ").size());
  REQUIRE(run_quiet(command + " --threads 1 --out " + again.string()).code == 0);
  auto a = j["metrics"];
  auto b = json::parse(slurp(again / "report.json"))["metrics"];
  a.erase("wall_s");
  b.erase("wall_s");
  CHECK(a == b);
  std::filesystem::remove_all(out);
  std::filesystem::remove_all(again);
}

TEST_CASE("sim --json prints report.json's document with its provenance") {
  const auto j = parse(run_quiet(kQuickSim + " --json"));
  CHECK(j["schema_version"].is_number_integer());
  CHECK(j["provenance"]["seed"].is_number_integer());
  check_integers(j["metrics"], {"measurements", "frames"});
  check_no_noise(j);
}

TEST_CASE("accuracy --json: counts are integers, provenance present, no float noise") {
  const auto j = parse(run_quiet("accuracy --network fig-3.1 --trials 20 --json"));
  check_integers(j, {"trials", "failed_trials", "seed"});
  check_integers(j["network"], {"nodes", "nodes_nees_in_band"});
  for (const auto& n : j["nodes"]) check_integers(n, {"trials_resolved", "nees_dof"});
  CHECK(j["provenance"]["trials"] == 20);
  CHECK(j["provenance"]["plugin"] == "joint");
  CHECK(j["provenance"].contains("git_commit"));
  check_no_noise(j);
}

TEST_CASE("dxl and lidar --json on simulated devices: integers stay integers, no float noise") {
  const auto monitor = parse_lines(run_quiet("dxl --port sim:1 --json monitor 1 --count 3"));
  REQUIRE(monitor.size() == 3);
  for (const auto& s : monitor) {
    check_integers(s, {"id", "position", "temperature_c"});
    check_no_noise(s);
  }
  const auto read = parse_lines(run_quiet("lidar --sim --json read --count 5"));
  REQUIRE(read.size() == 6);  // five readings and the summary
  for (const auto& s : read) check_no_noise(s);
  check_integers(read[0], {"distance_cm"});
  check_integers(read.back(), {"count", "invalid", "errors", "recoveries"});
}

TEST_CASE("JSON errors name the error's own kind") {
  SECTION("a port that does not exist is not_found, not a usage error") {
    const auto j = parse(run_quiet("dxl --port /dev/swarmloc-no-such-port --json ping 1"));
    CHECK(j["error"] == "not_found");
  }
  SECTION("a mistyped item name is a usage error") {
    const auto j = parse(run_quiet("dxl --port sim:1 --json get 1 speed"));
    CHECK(j["error"] == "usage");
  }
  SECTION("accuracy: an unknown network is a usage error") {
    const auto j = parse(run_quiet("accuracy --network nope --json"));
    CHECK(j["error"] == "usage");
  }
}
