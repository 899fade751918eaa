#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "swarmloc/runtime/config.hpp"
#include "swarmloc/sensing/sensor_characterization.hpp"

using namespace swarmloc;
using runtime::parse_unit_config;

namespace {

const char* kGood = R"(
unit: S1
swarm: lab
transport: {kind: mqtt, host: 127.0.0.1, port: 1884}
servo: {endpoint: "serial:/dev/swarmloc/dxl?baud=1000000", id: 1, zero_step: 2037}
lidar: {endpoint: "i2c:/dev/i2c-1", rate_hz: 20, model: {k: 0.1007, b: 2.6578, sigma_cm: [[500, 4], [1000, 2], [8000, 6]]}}
camera: {endpoint: "v4l2:/dev/video0", width: 1920, height: 1080, exposure_ms: 8}
angle_sigma_rad: [[1000, 0.002], [8000, 0.003]]
measure: {readings_per_target: 5}
targets:
  - {id: S2, upper: {hue: [84, 96]}, lower: {hue: [149, 161]}}
)";

std::string with(const std::string& from, const std::string& to) {
  std::string s = kGood;
  const auto at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}

}  // namespace

TEST_CASE("a complete unit.yaml is read with its endpoints, model and targets") {
  auto c = parse_unit_config(kGood, "unit.yaml");
  REQUIRE(c.ok());
  CHECK(c->unit == "S1");
  CHECK(c->transport.kind == transport::TransportKind::mqtt);
  CHECK(c->transport.port == 1884);
  CHECK(c->servo_endpoint.scheme == runtime::EndpointScheme::serial);
  CHECK(c->servo_endpoint.path == "/dev/swarmloc/dxl");
  CHECK(c->servo_endpoint.params.at("baud") == "1000000");
  CHECK(c->lidar_endpoint.scheme == runtime::EndpointScheme::i2c);
  CHECK(c->camera_endpoint.path == "/dev/video0");
  CHECK(c->zero_step == 2037);
  REQUIRE(c->lidar_model.has_value());
  CHECK(c->lidar_model->k == Approx(0.1007));
  CHECK(c->lidar_model->unit == "S1");
  CHECK(c->lidar_model->sigma_cm.at(1000) == Approx(2.0));
  CHECK(c->angle_sigma_rad.at(8000) == Approx(0.003));
  CHECK(c->readings_per_target == 5);
  REQUIRE(c->targets.size() == 1);
  CHECK(c->targets[0].colours.upper.h_min == 84);
  CHECK(c->targets[0].radius_mm == Approx(53.0));
}

TEST_CASE("time.source is read by name and printed by the same name") {
  CHECK(parse_unit_config(kGood, "unit.yaml")->time.source == timesync::TimeSource::in_band);
  auto c = parse_unit_config(kGood + std::string("time: {source: system}\n"), "unit.yaml");
  REQUIRE(c.ok());
  CHECK(c->time.source == timesync::TimeSource::system);
  CHECK(timesync::to_string(c->time.source) == "system");
  CHECK(timesync::to_string(timesync::TimeSource::in_band) == "in_band");
}

TEST_CASE("unit-config errors name the file, the line and the key") {
  struct Case {
    std::string text;
    std::string key;
  };
  const std::vector<Case> cases{
      {with("k: 0.1007", "k: fast"), "unit.yaml:6: lidar.model.k: expected a number, got 'fast'"},
      {with("zero_step: 2037", "zero_step: 5000"),
       "unit.yaml:5: servo.zero_step: must be in 0..4095"},
      {with("rate_hz: 20", "rate_hz: 20, speed: 3"), "unit.yaml:6: lidar.speed: unknown key"},
      {with("\"i2c:/dev/i2c-1\"", "\"spi:/dev/spidev0\""),
       "unit.yaml:6: lidar.endpoint: unknown endpoint scheme 'spi'"},
      {with("kind: mqtt", "kind: carrier-pigeon"),
       "unit.yaml:4: transport.kind: 'carrier-pigeon' unknown (in_process, mqtt)"},
      {kGood + std::string("time: {source: gps}\n"),
       "unit.yaml:12: time.source: 'gps' unknown (in_band, system)"},
      {with("readings_per_target: 5", "readings_per_target: 0"),
       "unit.yaml:9: measure.readings_per_target"},
      {with("[[1000, 0.002], [8000, 0.003]]", "[[1000, 0.002], [800, 0.003]]"),
       "unit.yaml:8: angle_sigma_rad"},
      {with("id: S2", "id: S1"), "unit.yaml:11: targets[0].id: a unit cannot measure itself"},
      {with("hue: [84, 96]", "hue: [84, 300]"), "unit.yaml:11: targets[0]"},
      {with("unit: S1", "unit: S/1"), "unit.yaml:2: unit"},
      {with("exposure_ms: 8", "exposure_ms: 0"),
       "unit.yaml:7: camera.exposure_ms"},  // no exposure at all
      {with("exposure_ms: 8", "exposure_ms: 0.04"),
       "unit.yaml:7: camera.exposure_ms"},  // 0 in 100 µs units
  };
  for (const auto& c : cases) {
    auto r = parse_unit_config(c.text, "unit.yaml");
    INFO(c.key);
    REQUIRE_FALSE(r.ok());
    CHECK_THAT(r.error().message, Catch::Contains(c.key));
  }
}

TEST_CASE("camera.latency_ms is absent until calibrated, read when given, refused when absurd") {
  auto d = parse_unit_config(kGood, "unit.yaml");
  REQUIRE(d.ok());
  CHECK_FALSE(d->camera_latency_ms.has_value());
  auto c =
      parse_unit_config(with("exposure_ms: 8", "exposure_ms: 8, latency_ms: 29.5"), "unit.yaml");
  REQUIRE(c.ok());
  REQUIRE(c->camera_latency_ms.has_value());
  CHECK(*c->camera_latency_ms == Approx(29.5));
  for (const std::string bad : {"30000", "late", ".inf"}) {
    auto r = parse_unit_config(with("exposure_ms: 8", "exposure_ms: 8, latency_ms: " + bad),
                               "unit.yaml");
    INFO(bad);
    REQUIRE_FALSE(r.ok());
    CHECK_THAT(r.error().message, Catch::Contains("unit.yaml:7: camera.latency_ms"));
  }
}

TEST_CASE("a unit config without targets or unit id is refused") {
  auto r = parse_unit_config("unit: S1\n", "u.yaml");
  REQUIRE_FALSE(r.ok());
  CHECK_THAT(r.error().message, Catch::Contains("u.yaml: targets"));
  auto r2 = parse_unit_config("targets: [{id: S2}]\n", "u.yaml");
  REQUIRE_FALSE(r2.ok());
  CHECK_THAT(r2.error().message, Catch::Contains("u.yaml: unit"));
}

TEST_CASE(
    "transport.connect_timeout_s: 30 s unless given, 0 waits forever, a bad value names file and "
    "key") {
  auto d = parse_unit_config(kGood, "unit.yaml");
  REQUIRE(d.ok());
  CHECK(d->transport.connect_timeout_s == Approx(30.0));
  for (const auto& [text, seconds] :
       std::vector<std::pair<std::string, double>>{{"0", 0.0}, {"2.5", 2.5}, {"600", 600.0}}) {
    auto c = parse_unit_config(with("port: 1884}", "port: 1884, connect_timeout_s: " + text + "}"),
                               "unit.yaml");
    INFO(text);
    REQUIRE(c.ok());
    CHECK(c->transport.connect_timeout_s == Approx(seconds));
  }
  for (const std::string bad : {"-1", "soon", ".nan", "[1, 2]"}) {
    auto c = parse_unit_config(with("port: 1884}", "port: 1884, connect_timeout_s: " + bad + "}"),
                               "unit.yaml");
    INFO(bad);
    REQUIRE_FALSE(c.ok());
    CHECK_THAT(c.error().message, Catch::Contains("unit.yaml:4: transport.connect_timeout_s"));
  }
}

TEST_CASE("endpoint strings: scheme, path and parameters") {
  auto e = runtime::parse_endpoint("serial:/dev/ttyUSB0?baud=57600&latency=1", "servo.endpoint");
  REQUIRE(e.ok());
  CHECK(e->params.at("latency") == "1");
  CHECK(e->str() == "serial:/dev/ttyUSB0?baud=57600&latency=1");
  CHECK(runtime::parse_endpoint("mcp2221:", "lidar.endpoint").ok());
  CHECK(runtime::parse_endpoint("sim:", "camera.endpoint").ok());
  auto bad = runtime::parse_endpoint("serial:", "servo.endpoint");
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("servo.endpoint"));
  CHECK_FALSE(runtime::parse_endpoint("/dev/ttyUSB0", "x").ok());
  CHECK_FALSE(runtime::parse_endpoint("serial:/dev/x?baud", "x").ok());
}

// Regression found by fuzz/fuzz_unit_config.cpp
// (fuzz/corpus/unit_config/regression-mapping-as-key.yaml): yaml-cpp threw a bad conversion out of
// parse_unit_config and `swarmloc unit` terminated.
TEST_CASE(
    "unit config: a mapping used as a key is an error naming the file and line, not a crash") {
  auto r = parse_unit_config(
      "unit: S1\nswarm: lab\ntransport: {kind: mqtt, {hue: [149, 161]}, radius_mm: 53}\n",
      "unit.yaml");
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == hal::ErrorKind::invalid_argument);
  CHECK_THAT(r.error().message, Catch::StartsWith("unit.yaml:3: "));
}

TEST_CASE(
    "lidar.power_en.start: on unless given, as_is and off read, anything else names file and key") {
  const std::string pe = "sigma_cm: [[500, 4], [1000, 2], [8000, 6]]}}";
  auto d = parse_unit_config(
      with(pe, pe.substr(0, pe.size() - 1) + ", power_en: {chip: gpiochip0, line: 17}}"),
      "unit.yaml");
  REQUIRE(d.ok());
  REQUIRE(d->lidar_power_en);
  CHECK(d->lidar_power_en->start == runtime::GpioStartLevel::on);
  for (const auto& [text, level] : std::vector<std::pair<std::string, runtime::GpioStartLevel>>{
           {"on", runtime::GpioStartLevel::on},
           {"off", runtime::GpioStartLevel::off},
           {"as_is", runtime::GpioStartLevel::as_is}}) {
    auto c = parse_unit_config(
        with(pe, pe.substr(0, pe.size() - 1) +
                     ", power_en: {chip: gpiochip0, line: 17, start: " + text + "}}"),
        "unit.yaml");
    INFO(text);
    REQUIRE(c.ok());
    CHECK(c->lidar_power_en->start == level);
  }
  for (const std::string bad : {"high", "1", "[on]", "ON"}) {
    auto c = parse_unit_config(
        with(pe, pe.substr(0, pe.size() - 1) +
                     ", power_en: {chip: gpiochip0, line: 17, start: " + bad + "}}"),
        "unit.yaml");
    INFO(bad);
    REQUIRE_FALSE(c.ok());
    CHECK_THAT(c.error().message, Catch::Contains("unit.yaml:6: lidar.power_en.start"));
  }
}

TEST_CASE("camera.reopen_after_timeouts: 5 unless given, 0 never, a bad value names file and key") {
  auto d = parse_unit_config(kGood, "unit.yaml");
  REQUIRE(d.ok());
  CHECK(d->camera_reopen_after_timeouts == 5);
  for (const auto& [text, n] :
       std::vector<std::pair<std::string, int>>{{"0", 0}, {"1", 1}, {"12", 12}}) {
    auto c = parse_unit_config(
        with("exposure_ms: 8}", "exposure_ms: 8, reopen_after_timeouts: " + text + "}"),
        "unit.yaml");
    INFO(text);
    REQUIRE(c.ok());
    CHECK(c->camera_reopen_after_timeouts == n);
  }
  for (const std::string bad : {"-1", "2.5", "often", "100000"}) {
    auto c = parse_unit_config(
        with("exposure_ms: 8}", "exposure_ms: 8, reopen_after_timeouts: " + bad + "}"),
        "unit.yaml");
    INFO(bad);
    REQUIRE_FALSE(c.ok());
    CHECK_THAT(c.error().message, Catch::Contains("unit.yaml:7: camera.reopen_after_timeouts"));
  }
}

TEST_CASE(
    "characterization: names the thesis unit the simulator uses, or a file beside unit.yaml") {
  const std::string base = with(
      "lidar: {endpoint: \"i2c:/dev/i2c-1\", rate_hz: 20, model: {k: 0.1007, b: 2.6578, sigma_cm: "
      "[[500, 4], [1000, 2], [8000, 6]]}}\n",
      "lidar: {endpoint: \"i2c:/dev/i2c-1\", rate_hz: 20}\n");
  std::string no_table = base;
  no_table.erase(no_table.find("angle_sigma_rad:"),
                 std::string("angle_sigma_rad: [[1000, 0.002], [8000, 0.003]]\n").size());
  const auto thesis = sensing::thesis_characterization("S2");
  REQUIRE(thesis.ok());

  SECTION("a thesis unit by name: its model, its angle table, and its zero step unless given") {
    std::string y = no_table + "characterization: thesis-S2\n";
    y.replace(y.find(", zero_step: 2037"), std::string(", zero_step: 2037").size(), "");
    auto c = parse_unit_config(y, "unit.yaml");
    REQUIRE(c.ok());
    REQUIRE(c->lidar_model.has_value());
    CHECK(c->lidar_model->k == thesis->lidar.k);
    CHECK(c->lidar_model->b == thesis->lidar.b);
    CHECK(c->lidar_model->unit == "S1");  // the unit it runs on, as for an inline model
    for (double d : {404.8, 1014.4, 5000.0, 8634.4}) {
      CHECK(c->lidar_model->sigma_cm.at(d) == thesis->lidar.sigma_cm.at(d));
      CHECK(c->angle_sigma_rad.at(d) == thesis->angle.sigma_rad.at(d));
    }
    CHECK(c->zero_step == thesis->servo_zero_step);
  }
  SECTION("servo.zero_step given in unit.yaml wins") {
    auto c = parse_unit_config(no_table + "characterization: thesis-S2\n", "unit.yaml");
    REQUIRE(c.ok());
    CHECK(c->zero_step == 2037);
  }
  SECTION("a file relative to unit.yaml") {
    const auto dir = std::filesystem::temp_directory_path() / "swarmloc-test-characterization";
    std::filesystem::create_directories(dir / "sensors");
    {
      std::ofstream f(dir / "sensors" / "mine.yaml");
      f << "unit: mine\nlidar: {k: 0.1, b: 1.5, sigma_cm: [[500, 2.5], [8000, 2.5]], "
           "weak_return_rate: 0}\n"
           "angle: {sigma_rad: [[500, 0.004], [5000, 0.002]]}\nservo: {zero_step: 2040}\n";
    }
    auto c = parse_unit_config(no_table + "characterization: sensors/mine.yaml\n",
                               (dir / "unit.yaml").string());
    REQUIRE(c.ok());
    CHECK(c->lidar_model->k == Approx(0.1));
    CHECK(c->lidar_model->sigma_cm.at(3000) == Approx(2.5));
    CHECK(c->angle_sigma_rad.at(500) == Approx(0.004));
    std::filesystem::remove_all(dir);
  }
  SECTION("given twice, or unreadable, it is refused with the line and the key") {
    auto twice =
        parse_unit_config(kGood + std::string("characterization: thesis-S1\n"), "unit.yaml");
    REQUIRE_FALSE(twice.ok());
    CHECK_THAT(twice.error().message, Catch::StartsWith("unit.yaml:") &&
                                          Catch::Contains("characterization:") &&
                                          Catch::Contains("lidar.model"));
    auto missing =
        parse_unit_config(no_table + "characterization: nowhere.yaml\n", "/tmp/unit.yaml");
    REQUIRE_FALSE(missing.ok());
    CHECK_THAT(missing.error().message,
               Catch::Contains("characterization:") && Catch::Contains("nowhere.yaml"));
    auto unknown = parse_unit_config(no_table + "characterization: thesis-S9\n", "unit.yaml");
    REQUIRE_FALSE(unknown.ok());
    CHECK_THAT(unknown.error().message, Catch::Contains("S9"));
  }
}

TEST_CASE(
    "the loader reads what camera calibrate-centre writes: p_c and the width it was taken at") {
  auto c = parse_unit_config(
      with("exposure_ms: 8", "exposure_ms: 8, centre_column_px: 1003.5, image_width: 1920"),
      "unit.yaml");
  INFO((c.ok() ? std::string() : c.error().message));
  REQUIRE(c.ok());
  CHECK(c->controller.centre_column_px == Approx(1003.5));
  REQUIRE(c->camera_image_width.has_value());
  CHECK(*c->camera_image_width == 1920);
  // p_c measured on other frames than the unit runs at would aim elsewhere.
  auto other = parse_unit_config(
      with("exposure_ms: 8", "exposure_ms: 8, centre_column_px: 320.0, image_width: 640"),
      "unit.yaml");
  REQUIRE_FALSE(other.ok());
  CHECK_THAT(other.error().message,
             Catch::Contains("unit.yaml:7: camera.image_width: p_c (camera.centre_column_px) was "
                             "measured on 640 px wide frames but camera.width is 1920"));
}

TEST_CASE("landmark: holds the bring-up tools' colours, checked like a target's") {
  auto c = parse_unit_config(kGood + std::string("landmark:\n  upper: {hue: [100, 130], "
                                                 "value: [40, 255]}\n  lower: {hue: [15, 35]}\n"),
                             "unit.yaml");
  INFO((c.ok() ? std::string() : c.error().message));
  REQUIRE(c.ok());
  REQUIRE(c->landmark.has_value());
  CHECK(c->landmark->upper.h_min == 100);
  CHECK(c->landmark->upper.v_min == 40);
  CHECK(c->landmark->upper.s_min == swarmloc::vision::LandmarkColours{}.upper.s_min);  // default
  CHECK(c->landmark->lower.h_max == 35);
  CHECK_FALSE(parse_unit_config(kGood, "unit.yaml")->landmark.has_value());
  struct Case {
    std::string text, message;
  };
  const std::vector<Case> cases{
      {"landmark:\n  uper: {hue: [100, 130]}\n", "unit.yaml:13: landmark.uper: unknown key"},
      {"landmark:\n  lower: {hew: [1, 2]}\n", "unit.yaml:13: landmark.lower.hew: unknown key"},
      {"landmark:\n  upper: {hue: [10, 200]}\n",
       "unit.yaml:13: landmark.upper.hue[1]: expected an integer in [0, 179]"},
      {"landmark:\n  upper: {saturation: 90}\n",
       "unit.yaml:13: landmark.upper.saturation: expected [min, max]"},
      {"landmark:\n  detector: {particles: 100}\n",
       "unit.yaml:13: landmark.detector: the detector settings are the top-level `detector:`"},
  };
  for (const auto& k : cases) {
    auto r = parse_unit_config(kGood + k.text, "unit.yaml");
    INFO(k.text);
    REQUIRE_FALSE(r.ok());
    CHECK_THAT(r.error().message, Catch::StartsWith(k.message));
  }
  // A target's colours go through the same reader, with the target's own key path.
  auto t = parse_unit_config(with("upper: {hue: [84, 96]}", "upper: {hue: [84, 96], sat: [1, 2]}"),
                             "unit.yaml");
  REQUIRE_FALSE(t.ok());
  CHECK_THAT(t.error().message, Catch::StartsWith("unit.yaml:11: targets[0].upper.sat: unknown"));
}

TEST_CASE("detector: takes every particle detector setting, lidar.address the unit's address") {
  auto c = parse_unit_config(kGood + std::string("detector: {particles: 2000, seed: 9, "
                                                 "hit_weight: 0.9, border_px: 4, "
                                                 "detect_spread_size_ratio: 0.5}\n"),
                             "unit.yaml");
  INFO((c.ok() ? std::string() : c.error().message));
  REQUIRE(c.ok());
  CHECK(c->detector.particles == 2000);
  CHECK(c->detector.seed == 9);
  CHECK(c->detector.hit_weight == Approx(0.9));
  CHECK(c->detector.border_px == 4);
  CHECK(c->detector.detect_spread_size_ratio == Approx(0.5));
  auto bad = parse_unit_config(kGood + std::string("detector: {particles: 1}\n"), "unit.yaml");
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message,
             Catch::Contains("unit.yaml:12: detector: ") && Catch::Contains("particles"));

  CHECK(parse_unit_config(kGood, "unit.yaml")->lidar_address == 0x62);
  auto a = parse_unit_config(with("rate_hz: 20", "rate_hz: 20, address: 0x64"), "unit.yaml");
  REQUIRE(a.ok());
  CHECK(a->lidar_address == 0x64);
  auto odd = parse_unit_config(with("rate_hz: 20", "rate_hz: 20, address: 0x63"), "unit.yaml");
  REQUIRE_FALSE(odd.ok());
  CHECK_THAT(odd.error().message,
             Catch::Contains("unit.yaml:6: lidar.address: ") && Catch::Contains("odd"));
  auto far = parse_unit_config(with("rate_hz: 20", "rate_hz: 20, address: 0x80"), "unit.yaml");
  REQUIRE_FALSE(far.ok());
  CHECK_THAT(far.error().message,
             Catch::Contains("unit.yaml:6: lidar.address: expected an integer"));
}
