// `swarmloc unit --check`: the bring-up checklist on the executable itself. A fully simulated
// unit.yaml passes (the scenario's world and the bench), a device that is missing fails naming
// the item and what to do (exit 3), an invalid config or a real device beside sim.scenario is a
// config error (exit 2), a broker that is not there fails the broker item; a unit whose sim:
// devices stand alone on the bench runs (docs/runtime.md "Simulated devices").
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "broker.hpp"
#include "process.hpp"
#include "support/unreachable_port.hpp"

namespace fs = std::filesystem;
using namespace swarmloc::test;
using Catch::Contains;

namespace {

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("swarmloc-check-" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
};

// A unit.yaml with these endpoints, on the broker at `port`; `extra` adds top-level keys.
fs::path write_unit(const fs::path& dir, const std::string& name, int port,
                    const std::string& servo, const std::string& lidar, const std::string& camera,
                    const std::string& extra, int width = 640, int height = 480) {
  const auto f = dir / name;
  std::ofstream u(f);
  u << "unit: S1\nswarm: check\ntransport: {kind: mqtt, host: 127.0.0.1, port: " << port
    << ", connect_timeout_s: 3}\n"
    << "servo: {endpoint: \"" << servo << "\", id: 1}\n"
    << "lidar: {endpoint: \"" << lidar << "\", require_schedule: false}\n"
    << "camera: {endpoint: \"" << camera << "\", width: " << width << ", height: " << height
    << "}\n"
    << "characterization: thesis-S1\ndetector: {particles: 1000}\n"
    << "measure: {readings_per_target: 3, target_timeout_s: 10}\ntargets: [{id: S2}]\n"
    << extra;
  return f;
}

// The one JSON object `--json` prints (stderr is mixed in by run_swarmloc).
nlohmann::json json_of(const std::string& out) {
  const auto at = out.rfind("\n{", out.size() - 2);
  const std::string line = out.substr(at == std::string::npos ? 0 : at + 1);
  return nlohmann::json::parse(line.substr(0, line.find('\n')));
}

const nlohmann::json& item(const nlohmann::json& j, const std::string& name) {
  for (const auto& i : j.at("items"))
    if (i.at("name") == name) return i;
  FAIL("no item " << name);
  return j;
}

}  // namespace

TEST_CASE("unit --check passes on a fully simulated unit.yaml, in a world and on the bench") {
  Broker broker;
  REQUIRE(broker.start());
  TempDir dir;
  // fig-3.1's cameras are 1920x1080, the bench's what camera.width/height ask for.
  const auto world =
      write_unit(dir.path, "world.yaml", broker.port(),
                 "sim:", "sim:", "sim:", "sim: {scenario: fig-3.1, seed: 1}\n", 1920, 1080);
  const auto bench = write_unit(dir.path, "bench.yaml", broker.port(), "sim:", "sim:", "sim:", "");
  for (const auto& f : {world, bench}) {
    const auto r = run_swarmloc("unit --check --json --config " + f.string());
    INFO(f << "\n" << r.out);
    CHECK(r.code == 0);
    const auto j = json_of(r.out);
    CHECK(j.at("ok") == true);
    CHECK(j.at("exit_code") == 0);
    std::vector<std::string> names;
    for (const auto& i : j.at("items")) {
      names.push_back(i.at("name"));
      CHECK(i.at("ok") == true);
      CHECK(i.at("remedy").is_null());
    }
    CHECK(names == std::vector<std::string>{"config", "servo", "lidar", "camera", "broker",
                                            "schedule", "time"});
    CHECK_THAT(item(j, "servo").at("detail").get<std::string>(), Contains("model 1060"));
    CHECK_THAT(item(j, "camera").at("detail").get<std::string>(),
               Contains(f == world ? "1920x1080" : "640x480"));
  }
  // A camera size the world's camera does not have fails, saying which it has.
  const auto wrong =
      write_unit(dir.path, "wrong.yaml", broker.port(),
                 "sim:", "sim:", "sim:", "sim: {scenario: fig-3.1, seed: 1}\n", 640, 480);
  const auto w = run_swarmloc("unit --check --config " + wrong.string());
  CHECK(w.code == 3);
  CHECK_THAT(w.out, Contains("FAIL  camera") && Contains("simulated camera is 1920x1080"));
  // The text form: one line per item, and the verdict.
  const auto r = run_swarmloc("unit --check --config " + bench.string());
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Contains("ok    servo") && Contains("ok    broker") &&
                        Contains("all 7 checks passed"));
}

TEST_CASE("unit --check names a missing device and what to do, and checks the others") {
  Broker broker;
  REQUIRE(broker.start());
  TempDir dir;
  const auto f = write_unit(dir.path, "unit.yaml", broker.port(),
                            "serial:/dev/swarmloc-no-such-tty", "sim:", "sim:", "");
  const auto r = run_swarmloc("unit --check --config " + f.string());
  INFO(r.out);
  CHECK(r.code == 3);
  CHECK_THAT(r.out, Contains("FAIL  servo") && Contains("/dev/swarmloc-no-such-tty") &&
                        Contains("-> plug the U2D2 in"));
  CHECK_THAT(r.out,
             Contains("ok    lidar") && Contains("ok    camera") && Contains("ok    broker"));
  CHECK_THAT(r.out, Contains("1 of 7 checks failed (exit 3)"));
  const auto j = json_of(run_swarmloc("unit --check --json --config " + f.string()).out);
  CHECK(j.at("ok") == false);
  CHECK(j.at("exit_code") == 3);
  CHECK(item(j, "servo").at("ok") == false);
  CHECK_THAT(item(j, "servo").at("remedy").get<std::string>(), Contains("udev"));
}

TEST_CASE("unit --check: an invalid config and a real device beside sim.scenario exit 2") {
  TempDir dir;
  UnreachablePort closed;
  const auto bad =
      write_unit(dir.path, "bad.yaml", closed.port(), "sim:", "sim:", "sim:", "camera_typo: 1\n");
  auto r = run_swarmloc("unit --check --config " + bad.string());
  INFO(r.out);
  CHECK(r.code == 2);
  CHECK_THAT(r.out, Contains("FAIL  config") && Contains("camera_typo"));
  const auto mixed = write_unit(dir.path, "mixed.yaml", closed.port(), "serial:/dev/ttyUSB0",
                                "sim:", "sim:", "sim: {scenario: fig-3.1}\n");
  r = run_swarmloc("unit --check --json --config " + mixed.string());
  INFO(r.out);
  CHECK(r.code == 2);
  CHECK_THAT(item(json_of(r.out), "config").at("detail").get<std::string>(),
             Contains("servo.endpoint") && Contains("remove sim.scenario"));
  // The runtime refuses the same file the same way.
  r = run_swarmloc("unit --config " + mixed.string());
  CHECK(r.code == 2);
  CHECK_THAT(r.out, Contains("remove sim.scenario"));
}

TEST_CASE("unit --check fails the broker item when nothing listens, and never runs the unit") {
  TempDir dir;
  UnreachablePort closed;
  const auto f = write_unit(dir.path, "unit.yaml", closed.port(), "sim:", "sim:", "sim:", "");
  const auto r = run_swarmloc("unit --check --config " + f.string());
  INFO(r.out);
  CHECK(r.code == 3);
  CHECK_THAT(r.out, Contains("FAIL  broker") && Contains("connection refused") &&
                        Contains("-> start the broker on 127.0.0.1:"));
  CHECK_THAT(r.out, !Contains("measurements published"));
  CHECK(run_swarmloc("unit --check --duration 5 --config " + f.string()).code == 2);
}

TEST_CASE(
    "a unit whose sim: devices stand alone on the bench runs, and a missing real one "
    "stops it naming the key") {
  Broker broker;
  REQUIRE(broker.start());
  TempDir dir;
  const auto bench = write_unit(dir.path, "bench.yaml", broker.port(), "sim:", "sim:", "sim:", "");
  auto r = run_swarmloc("unit --json --quiet --duration 2 --config " + bench.string());
  INFO(r.out);
  REQUIRE(r.code == 0);
  const auto j = json_of(r.out);
  CHECK(j.at("frames").get<int>() > 0);  // the bench camera fed the detector
  CHECK(j.at("connected") == true);
  const auto mixed = write_unit(dir.path, "mixed.yaml", broker.port(),
                                "serial:/dev/swarmloc-no-such-tty", "sim:", "sim:", "");
  r = run_swarmloc("unit --config " + mixed.string());
  CHECK(r.code == 3);
  CHECK_THAT(r.out, Contains("servo.endpoint") && Contains("/dev/swarmloc-no-such-tty"));
  CHECK_THAT(r.out, !Contains("cannot be mixed"));
}

TEST_CASE(
    "the bring-up flow: calibrate-centre --write on the simulated camera, then unit --check "
    "reads the same file and passes") {
  Broker broker;
  REQUIRE(broker.start());
  TempDir dir;
  const auto f = write_unit(dir.path, "unit.yaml", broker.port(), "sim:", "sim:", "sim:",
                            "landmark: {upper: {hue: [100, 120]}, lower: {hue: [15, 35]}}\n");
  const auto c =
      run_swarmloc("camera calibrate-centre --config " + f.string() + " --frames 5 --write --json");
  INFO(c.out);
  REQUIRE(c.code == 0);
  const auto cj = json_of(c.out);
  CHECK(cj.at("written") == true);
  CHECK(cj.at("image_width") == 640);
  // The bench camera's landmark stands straight ahead: p_c is the image's centre column.
  CHECK(cj.at("centre_column_px").get<double>() == Approx(320).margin(3));
  std::ifstream in(f);
  const std::string written{std::istreambuf_iterator<char>(in), {}};
  CHECK_THAT(written, Contains("centre_column_px: ") && Contains("image_width: 640"));

  const auto r = run_swarmloc("unit --check --json --config " + f.string());
  INFO(r.out);
  CHECK(r.code == 0);
  const auto j = json_of(r.out);
  CHECK(j.at("ok") == true);
  CHECK(item(j, "config").at("ok") == true);
}
