// One unit.yaml from bring-up to runtime: `camera calibrate-centre --write` puts p_c into the
// file in place and `swarmloc unit` loads what it wrote; `detect` looks for the unit's colours
// and refuses a typo in them; `dxl`, `lidar` take the unit's endpoints from --config.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "process.hpp"
#include "swarmloc/vision/render.hpp"

namespace {

namespace fs = std::filesystem;
using swarmloc::test::run_swarmloc;
namespace vision = swarmloc::vision;

std::string read(const fs::path& p) {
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

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (auto at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

fs::path temp_dir(const std::string& name) {
  auto d = fs::temp_directory_path() / ("swarmloc-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A 1920x1080 still of a blue-over-yellow landmark (not the built-in green over red) centred
// on column `cx`.
fs::path landmark_png(const fs::path& dir, double cx) {
  vision::Scene scene;
  vision::RenderedLandmark l;
  l.cx = cx;
  l.upper = vision::hsv_to_bgr({110, 200, 200});
  l.lower = vision::hsv_to_bgr({25, 200, 200});
  scene.landmark = l;
  auto f = vision::render_frame(scene, vision::PixelFormat::bgr24);
  REQUIRE(f.ok());
  const cv::Mat m(f->height, f->width, CV_8UC3, f->bytes.data(),
                  static_cast<std::size_t>(f->stride));
  const auto file = dir / ("landmark-" + std::to_string(static_cast<int>(cx)) + ".png");
  REQUIRE(cv::imwrite(file.string(), m));
  return file;
}

// configs/unit-S1.yaml (sim: devices, comments, a flow-style camera: map) with S2 given the
// landmark's colours, and a broker that refuses at once.
fs::path unit_yaml(const fs::path& dir) {
  const fs::path src(SWARMLOC_SOURCE_DIR);
  std::string u = read(src / "configs/unit-S1.yaml");
  u = replaced(u, "transport: {kind: mqtt, host: 127.0.0.1, port: 1883}",
               "transport: {kind: mqtt, host: 127.0.0.1, port: 1, connect_timeout_s: 1}");
  u = replaced(u, "  - {id: S2}", "  - {id: S2, upper: {hue: [100, 120]}, lower: {hue: [15, 35]}}");
  std::ofstream(dir / "unit.yaml") << u;
  return dir / "unit.yaml";
}

}  // namespace

TEST_CASE("calibrate-centre --write keeps unit.yaml's comments and order, and unit loads it") {
  const auto d = temp_dir("centre");
  const auto unit = unit_yaml(d);
  const std::string original = read(unit);
  const auto r = run_swarmloc("camera calibrate-centre --config " + unit.string() + " --image " +
                              landmark_png(d, 1003).string() + " --write --json");
  INFO(r.out);
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["centre_column_px"].get<double>() == Approx(1003).margin(2));
  CHECK(j["image_width"] == 1920);
  const std::string written = read(unit);
  CHECK_THAT(written, Catch::StartsWith("# Sensor unit S1 of the thesis"));  // comments kept
  CHECK_THAT(written, Catch::Contains("camera: {endpoint: \"sim:\", width: 1920, height: 1080, "
                                      "exposure_ms: 10, latency_ms: 29.4, centre_column_px: 10"));
  CHECK_THAT(written, Catch::Contains(", image_width: 1920}\n"));
  // Only the camera: line changed.
  const auto line_end = [](const std::string& s) { return s.find('\n', s.find("camera: {")); };
  CHECK(written.substr(line_end(written)) == original.substr(line_end(original)));

  // A second --write updates the values instead of adding keys.
  const auto again = run_swarmloc("camera calibrate-centre --config " + unit.string() +
                                  " --image " + landmark_png(d, 900).string() + " --write --json");
  INFO(again.out);
  REQUIRE(again.code == 0);
  const std::string rewritten = read(unit);
  CHECK(count(rewritten, "centre_column_px") == 1);
  CHECK(count(rewritten, "image_width") == 1);
  CHECK_THAT(rewritten, Catch::Contains("centre_column_px: 899.") ||
                            Catch::Contains("centre_column_px: 900."));

  // `swarmloc unit` reads the same file: it gets as far as the broker (refused: exit 3), with
  // no word about the config.
  const auto u = run_swarmloc("unit --config " + unit.string() + " --duration 5 -q");
  INFO(u.out);
  CHECK(u.code == 3);
  CHECK_THAT(u.out, !Catch::Contains("unknown key") && !Catch::Contains("unit.yaml:"));
  fs::remove_all(d);
}

TEST_CASE("detect --config looks for the unit's colours and refuses a typo in landmark:") {
  const auto d = temp_dir("detect");
  const auto unit = unit_yaml(d);
  const auto png = landmark_png(d, 700).string();
  // S2's colours (the first target): found where it is.
  const auto r = run_swarmloc("detect --config " + unit.string() + " --image " + png + " --json");
  INFO(r.out);
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["detected"] == true);
  CHECK(j["x"].get<double>() == Approx(700).margin(3));
  CHECK(j["colours_from"] == "target S2 of " + unit.string());
  // The built-in green over red finds nothing on it, and says whose colours it looked for.
  const auto plain = run_swarmloc("detect --image " + png);
  CHECK(plain.code != 0);
  CHECK_THAT(plain.out, Catch::Contains("no landmark") && Catch::Contains("built-in default"));
  // A target without colours (a sim: unit takes them from its world) is named.
  const auto s3 =
      run_swarmloc("detect --config " + unit.string() + " --image " + png + " --target S3");
  CHECK(s3.code == 2);
  CHECK_THAT(s3.out, Catch::Contains("targets[1] (S3): no upper/lower colours"));

  std::ofstream(unit, std::ios::app) << "landmark:\n  upper: {hue: [100, 120]}\n"
                                        "  lowr: {hue: [15, 35]}\n";
  const auto typo = run_swarmloc("detect --config " + unit.string() + " --image " + png);
  INFO(typo.out);
  CHECK(typo.code == 2);
  CHECK_THAT(typo.out, Catch::Contains(unit.string() + ":") &&
                           Catch::Contains(": landmark.lowr: unknown key (known: upper, lower"));
  fs::remove_all(d);
}

TEST_CASE("detect --help shows the built-in colours and detector defaults") {
  const auto r = run_swarmloc("detect --help");
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("upper: hue [45, 80], saturation [90, 255], value [50, 255]"));
  CHECK_THAT(r.out, Catch::Contains("lower: hue [170, 8], saturation [110, 255], value [50, 255]"));
  CHECK_THAT(r.out, Catch::Contains("particles 4000"));
  CHECK_THAT(r.out, Catch::Contains("--iterations INT:INT in [1 - 10000]=30"));
}

TEST_CASE("dxl and lidar take the unit's endpoints, IDs and address from --config") {
  const auto d = temp_dir("devices");
  const fs::path unit = unit_yaml(d);
  const auto rewrite = [&](const std::string& from, const std::string& to) {
    const std::string text = replaced(read(unit), from, to);
    std::ofstream(unit) << text;
  };
  rewrite("servo: {endpoint: \"sim:\", id: 1}", "servo: {endpoint: \"sim:\", id: 7}");
  // sim: -> the in-process simulated servo with the unit's servo.id, pinged without an ID.
  const auto ping = run_swarmloc("dxl --config " + unit.string() + " --json ping");
  INFO(ping.out);
  REQUIRE(ping.code == 0);
  CHECK(nlohmann::json::parse(ping.out)["id"] == 7);
  const auto get = run_swarmloc("dxl --config " + unit.string() + " --json get id");
  INFO(get.out);
  REQUIRE(get.code == 0);
  CHECK(nlohmann::json::parse(get.out)["value"] == 7);
  // An option on the command line wins over the config.
  const auto other = run_swarmloc("dxl --config " + unit.string() + " --port sim:3 --json ping 3");
  INFO(other.out);
  CHECK(other.code == 0);
  const auto none = run_swarmloc("dxl --port sim:3 ping");
  CHECK(none.code == 2);
  CHECK_THAT(none.out, Catch::Contains("servo ID is missing"));

  // lidar.endpoint sim: -> the simulated LIDAR-Lite, at lidar.address.
  const auto probe = run_swarmloc("lidar --config " + unit.string() + " --json probe");
  INFO(probe.out);
  REQUIRE(probe.code == 0);
  CHECK(nlohmann::json::parse(probe.out)["address"] == "0x62");
  rewrite("  endpoint: \"sim:\"\n  rate_hz: 20",
          "  endpoint: \"sim:\"\n  address: 0x64\n  rate_hz: 20");
  const auto moved = run_swarmloc("lidar --config " + unit.string() + " --json probe");
  INFO(moved.out);
  CHECK(moved.code == 3);  // the simulated unit still answers 0x62 only
  CHECK_THAT(moved.out, Catch::Contains("0x64"));
  CHECK(run_swarmloc("lidar --config " + unit.string() + " --address 0x62 probe").code == 0);
  // A config the unit would refuse is refused here too, as `swarmloc unit` says it.
  std::ofstream(unit, std::ios::app) << "servo_typo: 1\n";
  const auto bad = run_swarmloc("dxl --config " + unit.string() + " ping");
  CHECK(bad.code == 2);
  CHECK_THAT(bad.out, Catch::Contains("servo_typo: unknown key"));
  fs::remove_all(d);
}
