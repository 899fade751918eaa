#include <catch2/catch.hpp>

#include <dlfcn.h>
#include <stdlib.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "swarmloc/plugin_host/plugin.hpp"

using namespace swarmloc;
using namespace swarmloc::plugin_host;
namespace fs = std::filesystem;

namespace {
const fs::path kDir{SWARMLOC_TEST_PLUGIN_DIR};

std::vector<fs::path> test_dirs() {
  return {"/nonexistent/swarmloc", kDir};
}

estimation::Problem two_units() {
  estimation::Problem p;
  geometry::PoseGaussian g;
  g.mean = {1.0, 2.0, 0.5};
  g.cov = Eigen::Matrix3d::Identity();
  p.units.push_back({"S1", g});
  p.units.push_back({"S2", std::nullopt});
  p.measurements.push_back({0, 1, 1000.0, 0.1, 10.0, 0.002, 0.0});
  return p;
}

// Which test plugin's static initialiser ran last ("" when none did since the last call).
std::string plugin_code_ran() {
  const char* v = std::getenv("SWARMLOC_TEST_PLUGIN_RAN");
  std::string ran = v ? v : "";
  unsetenv("SWARMLOC_TEST_PLUGIN_RAN");
  return ran;
}

// A private directory holding `contents` as libswarmloc_estimator_<name>.so.
fs::path planted(const std::string& name, const std::string& contents) {
  const fs::path dir =
      fs::temp_directory_path() / ("swarmloc_loader_" + name + "_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / plugin_file_name(name), std::ios::binary) << contents;
  return dir;
}

std::string file_bytes(const fs::path& file, std::size_t n) {
  std::ifstream in(file, std::ios::binary);
  std::string s(n, '\0');
  in.read(s.data(), static_cast<std::streamsize>(n));
  s.resize(static_cast<std::size_t>(in.gcount()));
  return s;
}

bool mapped(const fs::path& file) {
  void* h = dlopen(file.c_str(), RTLD_NOW | RTLD_NOLOAD);
  if (!h) return false;
  dlclose(h);
  return true;
}
}  // namespace

TEST_CASE("a plugin is found by name in the search path and solves") {
  plugin_code_ran();
  auto est = Estimator::open("test_echo", "{}", test_dirs());
  REQUIRE(est.ok());
  CHECK(plugin_code_ran() == "test_echo");  // the marker the refusal tests rely on works
  CHECK(est->name() == "test_echo");
  CHECK(est->library().path() == kDir / "libswarmloc_estimator_test_echo.so");
  auto sol = est->solve(two_units());
  REQUIRE(sol.ok());
  CHECK(sol->units[0].resolution == estimation::Resolution::full_pose);
  CHECK(sol->units[0].pose.mean.y_mm == 2.0);
  CHECK(sol->units[1].resolution == estimation::Resolution::unresolved);
}

TEST_CASE("SWARMLOC_PLUGIN_PATH directories are searched first") {
  setenv("SWARMLOC_PLUGIN_PATH", ("/nowhere:" + kDir.string()).c_str(), 1);
  const auto dirs = default_plugin_dirs();
  unsetenv("SWARMLOC_PLUGIN_PATH");
  REQUIRE(dirs.size() == 4);  // two from the variable, then build tree and install dir
  CHECK(dirs[0] == "/nowhere");
  CHECK(dirs[1] == kDir);
  CHECK(Estimator::open("test_echo", "{}", dirs).ok());
}

TEST_CASE("a missing plugin lists every directory it looked in") {
  auto lib = load_plugin("nope", test_dirs());
  REQUIRE_FALSE(lib.ok());
  CHECK(lib.error().kind == hal::ErrorKind::not_found);
  const auto& msg = lib.error().message;
  CHECK_THAT(msg, Catch::Contains("libswarmloc_estimator_nope.so"));
  CHECK_THAT(msg, Catch::Contains("/nonexistent/swarmloc"));
  CHECK_THAT(msg, Catch::Contains(kDir.string()));
}

TEST_CASE("a plugin without the entry point is rejected naming the file and symbol") {
  auto lib = load_plugin("test_nosym", test_dirs());
  REQUIRE_FALSE(lib.ok());
  CHECK_THAT(lib.error().message, Catch::Contains("libswarmloc_estimator_test_nosym.so"));
  CHECK_THAT(lib.error().message, Catch::Contains("swarmloc_estimator_api"));
  CHECK_FALSE(mapped(kDir / "libswarmloc_estimator_test_nosym.so"));  // closed again
}

TEST_CASE("an ABI version mismatch is rejected before any plugin code runs") {
  plugin_code_ran();
  auto lib = load_plugin("test_badabi", test_dirs());
  REQUIRE_FALSE(lib.ok());
  CHECK(lib.error().kind == hal::ErrorKind::unsupported);
  CHECK_THAT(lib.error().message,
             Catch::Contains("ABI version " + std::to_string(SWARMLOC_ESTIMATOR_ABI_VERSION + 41)));
  CHECK_THAT(lib.error().message, Catch::Contains("test_badabi.so"));
  CHECK(plugin_code_ran().empty());  // not even its static initialiser
  CHECK_FALSE(mapped(kDir / "libswarmloc_estimator_test_badabi.so"));
}

TEST_CASE("a plugin without the info symbol is refused unloaded, naming the symbol") {
  plugin_code_ran();
  auto lib = load_plugin("test_noinfo", test_dirs());
  REQUIRE_FALSE(lib.ok());
  CHECK(lib.error().kind == hal::ErrorKind::not_found);
  CHECK_THAT(lib.error().message, Catch::Contains(SWARMLOC_ESTIMATOR_INFO_SYMBOL));
  CHECK_THAT(lib.error().message, Catch::Contains("test_noinfo.so"));
  CHECK(plugin_code_ran().empty());
}

TEST_CASE("a plugin whose name is not its file's name is refused unloaded") {
  plugin_code_ran();
  auto lib = load_plugin("test_badname", test_dirs());
  REQUIRE_FALSE(lib.ok());
  CHECK(lib.error().kind == hal::ErrorKind::protocol);
  CHECK_THAT(lib.error().message, Catch::Contains("'someone_else'"));
  CHECK_THAT(lib.error().message, Catch::Contains("'test_badname'"));
  CHECK_THAT(lib.error().message, Catch::Contains("libswarmloc_estimator_test_badname.so"));
  CHECK(plugin_code_ran().empty());
}

TEST_CASE("a plugin renamed to another plugin's file name is refused") {
  const auto echo = kDir / "libswarmloc_estimator_test_echo.so";
  const auto dir = planted("renamed", file_bytes(echo, fs::file_size(echo)));
  auto lib = load_plugin("renamed", {dir});
  fs::remove_all(dir);
  REQUIRE_FALSE(lib.ok());
  CHECK_THAT(lib.error().message, Catch::Contains("'test_echo'"));
  CHECK_THAT(lib.error().message, Catch::Contains("'renamed'"));
}

TEST_CASE("a path whose file name does not follow the plugin pattern is refused") {
  const auto dir = planted("x", "whatever");
  const auto odd = dir / "estimator.so";
  fs::rename(dir / plugin_file_name("x"), odd);
  auto lib = load_plugin(odd.string());
  fs::remove_all(dir);
  REQUIRE_FALSE(lib.ok());
  CHECK(lib.error().kind == hal::ErrorKind::invalid_argument);
  CHECK_THAT(lib.error().message, Catch::Contains("libswarmloc_estimator_<name>.so"));
}

TEST_CASE("a file that is not ELF, or is cut short, is refused without loading it") {
  const auto text = planted("text", "#!/bin/sh\necho not a library\n");
  auto lib = load_plugin("text", {text});
  fs::remove_all(text);
  REQUIRE_FALSE(lib.ok());
  CHECK(lib.error().kind == hal::ErrorKind::protocol);
  CHECK_THAT(lib.error().message, Catch::Contains("not an ELF file"));

  // The ELF header alone: its section header table points past the end of the file.
  const auto cut = planted("cut", file_bytes(kDir / "libswarmloc_estimator_test_echo.so", 64));
  lib = load_plugin("cut", {cut});
  fs::remove_all(cut);
  REQUIRE_FALSE(lib.ok());
  CHECK(lib.error().kind == hal::ErrorKind::protocol);
  CHECK_THAT(lib.error().message, Catch::Contains("malformed ELF file"));
  CHECK_THAT(lib.error().message, Catch::Contains("libswarmloc_estimator_cut.so"));
}

TEST_CASE("a failing create reports the plugin's own reason and the path") {
  auto est = Estimator::open("test_failcreate", "{}", test_dirs());
  REQUIRE_FALSE(est.ok());
  CHECK_THAT(est.error().message, Catch::Contains("param 'gain' is required"));
  CHECK_THAT(est.error().message, Catch::Contains("test_failcreate.so"));
}

TEST_CASE("a plugin answer with a bad resolution code is a protocol error") {
  auto est = Estimator::open("test_badanswer", "{}", test_dirs());
  REQUIRE(est.ok());
  auto sol = est->solve(two_units());
  REQUIRE_FALSE(sol.ok());
  CHECK(sol.error().kind == hal::ErrorKind::protocol);
  CHECK_THAT(sol.error().message, Catch::Contains("resolution code 7"));
}

TEST_CASE("a plugin's non-finite pose marks that unit only, the other units of the solve stand") {
  auto est = Estimator::open("test_nonfinite", "{}", test_dirs());
  REQUIRE(est.ok());
  REQUIRE(est->solve(two_units()).ok());  // the first answer is finite
  auto sol = est->solve(two_units());
  REQUIRE(sol.ok());
  CHECK(sol->units[0].resolution == estimation::Resolution::full_pose);
  CHECK_FALSE(sol->units[0].non_finite);
  CHECK(sol->units[1].resolution == estimation::Resolution::unresolved);
  CHECK(sol->units[1].non_finite);
}

TEST_CASE("smoothed(): called with its time where the table has it, refused where not") {
  auto est = Estimator::open("test_smoothing", "{}", test_dirs());
  REQUIRE(est.ok());
  CHECK(est->has_smoothed());
  REQUIRE(est->solve(two_units()).ok());
  auto sol = est->smoothed(two_units(), 12.5);
  REQUIRE(sol.ok());
  CHECK(sol->units[1].resolution == estimation::Resolution::position_only);
  CHECK(sol->units[1].pose.mean.x_mm == 12.5);
  CHECK(sol->units[1].pose.mean.y_mm == 1.0);  // the instance's state: one solve so far
  auto echo = Estimator::open("test_echo", "{}", test_dirs());
  REQUIRE(echo.ok());
  CHECK_FALSE(echo->has_smoothed());
  auto none = echo->smoothed(two_units(), 1.0);
  REQUIRE_FALSE(none.ok());
  CHECK(none.error().kind == hal::ErrorKind::unsupported);
  CHECK_THAT(none.error().message, Catch::Contains("no smoothed estimates"));
}

TEST_CASE("a table that predates smoothed() loads and solves, and one cut shorter is refused") {
  auto old = Estimator::open("test_oldtable", "{}", test_dirs());
  REQUIRE(old.ok());
  CHECK_FALSE(old->has_smoothed());  // its table ends before the field: never read
  CHECK(old->solve(two_units()).ok());
  auto cut = load_plugin("test_shorttable", test_dirs());
  REQUIRE_FALSE(cut.ok());
  CHECK(cut.error().kind == hal::ErrorKind::unsupported);
  CHECK_THAT(cut.error().message, Catch::Contains("function table of"));
}

TEST_CASE("a failing solve reports the plugin's last_error") {
  auto est = Estimator::open("test_echo", "{}", test_dirs());
  REQUIRE(est.ok());
  auto sol = est->solve(estimation::Problem{});
  REQUIRE_FALSE(sol.ok());
  CHECK_THAT(sol.error().message, Catch::Contains("no units"));
}

TEST_CASE("an invalid problem never reaches the plugin") {
  auto est = Estimator::open("test_echo", "{}", test_dirs());
  REQUIRE(est.ok());
  auto p = two_units();
  p.measurements[0].sigma_theta_rad = 0.0;
  auto sol = est->solve(p);
  REQUIRE_FALSE(sol.ok());
  CHECK_THAT(sol.error().message, Catch::Contains("measurements[0].sigma_theta"));
}

TEST_CASE("the library stays loaded while an estimator instance exists") {
  const fs::path file = kDir / "libswarmloc_estimator_test_echo.so";
  REQUIRE_FALSE(mapped(file));
  {
    auto lib = load_plugin(file.string());  // a path is taken as is
    REQUIRE(lib.ok());
    auto est = Estimator::create(std::move(*lib));
    REQUIRE(est.ok());
    lib = hal::make_error(hal::ErrorKind::io, "dropped");  // no other reference remains
    CHECK(mapped(file));
    Estimator moved = std::move(*est);
    CHECK(moved.solve(two_units()).ok());
  }
  CHECK_FALSE(mapped(file));
}

TEST_CASE("plugin names with path characters or nothing are rejected") {
  CHECK_FALSE(load_plugin("", test_dirs()).ok());
  auto r = load_plugin("a b", test_dirs());
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == hal::ErrorKind::invalid_argument);
  auto missing = load_plugin("/no/such/libx.so");
  REQUIRE_FALSE(missing.ok());
  CHECK_THAT(missing.error().message, Catch::Contains("/no/such/libx.so"));
}
