// Nonsense input must not pass: the real `swarmloc` executable given angles in degrees, ranges
// in metres, negative durations, huge seeds and truths in centimetres; the servo simulator
// answering only at its own baud rate.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using swarmloc::test::run_swarmloc;

fs::path temp_dir(const std::string& name) {
  auto d =
      fs::temp_directory_path() / ("swarmloc-inputs-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

fs::path write_file(const fs::path& dir, const std::string& name, const std::string& text) {
  std::ofstream(dir / name) << text;
  return dir / name;
}

// Readings of the landmark on a 609.6 mm tile grid from a unit at (−92.5, −96.4, −0.01)
// (Table 5.1, trial 2, Sensor 1) with honest noise: σρ = 25 mm, σθ = 0.002 rad.
json calibration_input(double theta_scale, double rho_scale) {
  const double u = -92.5, v = -96.4, phi = -0.0100;
  std::mt19937 rng(11);
  std::normal_distribution<double> n01(0.0, 1.0);
  json pts = json::array();
  for (int i = 1; i <= 4; ++i)
    for (int k = -2; k <= 2; ++k) {
      const double x = u + 609.6 * i, y = v + 609.6 * k;
      const double rho = std::hypot(x - u, y - v) + 25.0 * n01(rng);
      const double theta = std::atan2(y - v, x - u) - phi + 0.002 * n01(rng);
      pts.push_back({{"landmark", {{"x", x}, {"y", y}}},
                     {"rho", rho * rho_scale},
                     {"theta", theta * theta_scale}});
    }
  return {{"initial", {{"x", -100}, {"y", -100}, {"phi", 0}}},
          {"sigma_rho", 25.0},
          {"sigma_theta", 0.002},
          {"points", pts}};
}

// The JSON object on the first line of `out` that starts with '{' (stderr follows it).
json first_json(const std::string& out) {
  const auto at = out.find('{');
  REQUIRE(at != std::string::npos);
  return json::parse(out.substr(at, out.find("\n}", at) + 2 - at));
}

}  // namespace

TEST_CASE("calibrate reports the chi-square p-value and passes honest readings") {
  const auto dir = temp_dir("calib-ok");
  const auto f = write_file(dir, "c.json", calibration_input(1.0, 1.0).dump());
  const auto text = run_swarmloc("calibrate --input " + f.string());
  INFO(text.out);
  CHECK(text.code == 0);
  CHECK_THAT(text.out, Catch::Contains("chi-square p = "));
  CHECK_THAT(text.out, Catch::Contains("the residuals agree with the claimed sigma's"));
  const auto js = run_swarmloc("calibrate --json --input " + f.string());
  REQUIRE(js.code == 0);
  const auto fit = json::parse(js.out)["fit"];
  CHECK(fit["dof"] == 37);
  CHECK(fit["consistent"] == true);
  CHECK(fit["p_value"].get<double>() > 1e-3);
  CHECK(fit["significance"] == 1e-3);
  CHECK_FALSE(fit.contains("likely_cause"));
  fs::remove_all(dir);
}

TEST_CASE("calibrate fails when the readings contradict their sigma and names the unit") {
  const auto dir = temp_dir("calib-bad");
  SECTION("theta in degrees") {
    const auto f = write_file(dir, "deg.json", calibration_input(180.0 / M_PI, 1.0).dump());
    const auto r = run_swarmloc("calibrate --input " + f.string());
    INFO(r.out);
    CHECK(r.code == 1);
    CHECK_THAT(r.out, Catch::Contains("CONTRADICT"));
    CHECK_THAT(r.out, Catch::Contains("theta looks like degrees, not radians"));
    CHECK_THAT(r.out, Catch::Contains("swarmloc calibrate: the readings contradict their sigma's "
                                      "(chi-square: Q = "));
    const auto js = run_swarmloc("calibrate --json --input " + f.string());
    CHECK(js.code == 1);
    const auto fit = first_json(js.out)["fit"];
    CHECK(fit["consistent"] == false);
    CHECK(fit["p_value"].get<double>() < 1e-100);
    CHECK(fit["cost"].get<double>() > 1e5);
    CHECK_THAT(fit["likely_cause"].get<std::string>(), Catch::Contains("degrees"));
  }
  SECTION("rho in metres") {
    const auto f = write_file(dir, "m.json", calibration_input(1.0, 1e-3).dump());
    const auto r = run_swarmloc("calibrate --input " + f.string());
    INFO(r.out);
    CHECK(r.code == 1);
    CHECK_THAT(r.out, Catch::Contains("rho looks like metres, not millimetres"));
  }
  SECTION("the test can be turned off") {
    const auto f = write_file(dir, "deg.json", calibration_input(180.0 / M_PI, 1.0).dump());
    CHECK(run_swarmloc("calibrate --significance 0 --input " + f.string()).code == 0);
    const auto bad = run_swarmloc("calibrate --significance 2 --input " + f.string());
    CHECK(bad.code == 2);
    CHECK_THAT(bad.out, Catch::Contains("2 is outside 0..0.5"));
  }
  fs::remove_all(dir);
}

TEST_CASE("estimate rejects a bearing in degrees naming the measurement, with exit 2") {
  const auto dir = temp_dir("estimate");
  const auto f = write_file(dir, "p.json", R"({"units": [{"id": "S1", "pose": {"x": 0, "y": 0,
    "phi": 0}}, {"id": "S2"}], "measurements": [
    {"from": "S1", "to": "S2", "rho": 2558.4, "theta": 0.5, "sigma_rho": 25, "sigma_theta": 0.002},
    {"from": "S2", "to": "S1", "rho": 2.5584, "theta": 0.5, "sigma_rho": 25, "sigma_theta": 0.002}
    ]})");
  const auto r = run_swarmloc("estimate --input " + f.string());
  CHECK(r.code == 2);
  CHECK_THAT(r.out, Catch::Contains("measurements[1].rho: 2.5584 mm is below 10 mm"));
  CHECK_THAT(r.out, Catch::Contains("metres?"));
  fs::remove_all(dir);
}

TEST_CASE("estimate on a terminal says it is reading the problem from stdin") {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  REQUIRE(master >= 0);
  REQUIRE(::grantpt(master) == 0);
  REQUIRE(::unlockpt(master) == 0);
  const int slave = ::open(::ptsname(master), O_RDWR | O_NOCTTY);
  REQUIRE(slave >= 0);
  const auto dir = temp_dir("tty");
  const std::string err = (dir / "err").string();
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, slave, STDIN_FILENO);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, err.c_str(), O_WRONLY | O_CREAT, 0644);
  std::string exe = swarmloc::test::swarmloc_binary(), sub = "estimate";
  char* argv[] = {exe.data(), sub.data(), nullptr};
  pid_t pid = -1;
  REQUIRE(::posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv, environ) == 0);
  posix_spawn_file_actions_destroy(&fa);
  ::close(slave);
  // The terminal's end-of-file character (canonical mode): the user's Ctrl-D.
  const char eof = '\x04';
  REQUIRE(::write(master, &eof, 1) == 1);
  int st = 0;
  REQUIRE(::waitpid(pid, &st, 0) == pid);
  ::close(master);
  CHECK(WEXITSTATUS(st) == 2);  // an empty problem is not JSON
  CHECK_THAT(swarmloc::test::slurp(err),
             Catch::StartsWith("swarmloc estimate: reading the problem from stdin (Ctrl-D to end; "
                               "--help for the format)"));
  // From a file or a pipe nothing is said.
  const auto piped = run_swarmloc("estimate < /dev/null");
  CHECK(piped.code == 2);
  CHECK_THAT(piped.out, !Catch::Contains("reading the problem"));
  fs::remove_all(dir);
}

TEST_CASE("negative durations and impossible seeds are refused with the reason, readably") {
  struct Case {
    std::string args, says;
  };
  const std::vector<Case> cases{
      {"unit --config none.yaml --duration -1", "--duration: -1 is negative; must be >= 0 s"},
      {"base --config none.yaml --duration -5", "--duration: -5 is negative; must be >= 0 s"},
      {"dxl-sim --duration -1", "--duration: -1 is negative; must be >= 0 s"},
      {"sim --scenario fig-3.1 --seed 1e23", "--seed: 1e23 is outside 0..9223372036854775807"},
      {"sim --scenario fig-3.1 --seed 2.5", "--seed: 2.5 is not a whole number"},
      {"sim --scenario fig-3.1 --threads -1", "--threads: -1 is outside 0..4096"},
      {"detect --seed -3 x.png", "--seed: -3 is outside 0..9223372036854775807"},
  };
  for (const auto& c : cases) {
    const auto r = run_swarmloc(c.args);
    INFO(c.args << "\n" << r.out);
    CHECK(r.code == 2);
    CHECK_THAT(r.out, Catch::Contains(c.says));
    CHECK_THAT(r.out, !Catch::Contains("179769313486231570814527423731704356798070567525844996"));
  }
}

TEST_CASE("lidar characterize refuses truth given in centimetres and says so") {
  const auto dir = temp_dir("lidar");
  std::string csv = "true_mm,reading_cm\n";
  // The thesis' tile distances (404.8 mm, ...) typed in cm; readings about d/10 + 3 cm.
  for (const char* cm : {"40.48", "70.96", "101.44", "131.92"})
    for (int i = 0; i < 5; ++i)
      csv += std::string(cm) + "," + std::to_string(int(std::stod(cm)) + 3 + i % 2) + "\n";
  const auto f = write_file(dir, "rec.csv", csv);
  const auto r = run_swarmloc("lidar characterize " + f.string());
  INFO(r.out);
  CHECK(r.code == 2);
  CHECK_THAT(r.out, Catch::Contains("true_mm looks like centimetres"));
  fs::remove_all(dir);
}

TEST_CASE("dxl-sim answers only at its servos' baud rate, like real servos") {
  const auto dir = temp_dir("dxl-sim");
  const auto sim = swarmloc::test::spawn({swarmloc::test::swarmloc_binary(), "dxl-sim", "--ids",
                                          "1", "--baud", "1000000", "--json", "--duration", "60"},
                                         dir / "sim.out");
  std::string port;
  for (int i = 0; i < 500 && port.empty(); ++i) {
    const auto out = swarmloc::test::slurp(dir / "sim.out");
    if (out.find('\n') != std::string::npos) port = json::parse(out)["port"];
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  REQUIRE_FALSE(port.empty());
  const std::string dxl = "dxl --port " + port + " --retries 0 --timeout-ms 300 ";
  const auto wrong = run_swarmloc(dxl + "--baud 57600 ping 1");
  INFO(wrong.out);
  CHECK(wrong.code == 1);
  CHECK_THAT(wrong.out, Catch::Contains("timeout"));
  const auto right = run_swarmloc(dxl + "--baud 1000000 ping 1");
  INFO(right.out);
  CHECK(right.code == 0);
  const auto set = run_swarmloc(dxl + "--baud 1000000 set 1 baud_rate 1");
  CHECK_THAT(set.out, Catch::Contains("run the next command with --baud 57600"));
  CHECK(run_swarmloc(dxl + "--baud 57600 ping 1").code == 0);
  ::kill(sim.pid, SIGTERM);
  int st = 0;
  ::waitpid(sim.pid, &st, 0);
  fs::remove_all(dir);
}

TEST_CASE("estimate and base refuse inputs that are not files or too large, quoting nothing") {
  const auto d = temp_dir("sizes");
  const auto zero = run_swarmloc("estimate --input /dev/zero");
  CHECK(zero.code == 2);
  CHECK_THAT(zero.out, Catch::Contains("--input /dev/zero: not a regular file"));
  const auto dir = run_swarmloc("estimate --input " + d.string());
  CHECK(dir.code == 2);
  CHECK_THAT(dir.out, Catch::Contains("a directory, not a file"));
  // 100 000 units: refused at once, naming the limit (it used to run for minutes).
  std::string units = "{\"units\": [";
  for (int i = 0; i < 100000; ++i)
    units += (i ? ",{\"id\":\"U" : "{\"id\":\"U") + std::to_string(i) + "\"}";
  const auto big = write_file(d, "big.json", units + "], \"measurements\": []}");
  const auto r = run_swarmloc("estimate --plugin joint --input " + big.string());
  CHECK(r.code == 2);
  CHECK_THAT(r.out, Catch::Contains("100000 units and landmarks, more than the 10000"));
  // A config that is a device, or too large, names the file and never prints its contents.
  const auto b = run_swarmloc("base --config /dev/zero");
  CHECK(b.code == 2);
  CHECK_THAT(b.out, Catch::Contains("/dev/zero") && Catch::Contains("not a regular file"));
  const auto huge = write_file(d, "huge.yaml", "units: [" + std::string(2 << 20, ' ') + "]\n");
  const auto h = run_swarmloc("base --config " + huge.string());
  CHECK(h.code == 2);
  CHECK_THAT(h.out, Catch::Contains("more than the 1024 KiB"));
  fs::remove_all(d);
}

TEST_CASE("an alias bomb in base.yaml and a timeout of 1e300 s are refused naming the key") {
  const auto d = temp_dir("bomb");
  // 380 bytes that became 4 GB in 30 s as estimator params.
  std::string bomb =
      "estimator:\n  plugin: gaussian\n  params:\n    a: &a [x, x, x, x, x, x, x, x, x]\n";
  char prev = 'a';
  for (char n = 'b'; n <= 'h'; ++n, ++prev) {
    bomb += std::string("    ") + n + ": &" + n + " [";
    for (int i = 0; i < 9; ++i) bomb += std::string(i ? ", *" : "*") + prev;
    bomb += "]\n";
  }
  const auto b = write_file(d, "base.yaml", bomb + "units: [{id: S1}]\n");
  const auto r = run_swarmloc("base --config " + b.string());
  CHECK(r.code == 2);
  CHECK_THAT(r.out, Catch::Contains("base.yaml:5: YAML aliases (*name) are not accepted"));
  const auto e = run_swarmloc("estimate --config " + b.string() + " --input /dev/null");
  CHECK(e.code == 2);
  CHECK_THAT(e.out, Catch::Contains("YAML aliases"));
  const auto u =
      write_file(d, "unit.yaml",
                 "unit: S1\nswarm: s\nservo: {endpoint: \"sim:\", id: 1}\n"
                 "lidar: {endpoint: \"sim:\"}\ncamera: {endpoint: \"sim:\"}\n"
                 "measure: {target_timeout_s: 1e300}\n"
                 "targets: [{id: S2, upper: {hue: [100, 120]}, lower: {hue: [15, 35]}}]\n");
  const auto c = run_swarmloc("unit --check --config " + u.string());
  CHECK(c.code == 2);
  CHECK_THAT(c.out, Catch::Contains("measure.target_timeout_s: must be in (0, 3600] s"));
  fs::remove_all(d);
}
