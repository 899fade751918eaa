#include <catch2/catch.hpp>

#include <string>

#include "swarmloc/sensing/sensor_characterization.hpp"

using namespace swarmloc::sensing;

namespace {
const std::string kGood = R"(unit: X
lidar: {k: 0.1, b: 1.0, sigma_cm: [[500, 3.0], [5000, 2.0]], weak_return_rate: 0.05}
angle: {sigma_rad: [[500, 0.004], [5000, 0.002]]}
servo: {zero_step: 2040}
)";

std::string error_of(const std::string& yaml) {
  auto c = characterization_from_yaml(yaml, "unit.yaml");
  REQUIRE_FALSE(c.ok());
  return c.error().message;
}

std::string with(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}
}  // namespace

TEST_CASE(
    "sensors: a characterization file holds the LiDAR line, both sigma tables, weak rate and zero "
    "step") {
  auto c = characterization_from_yaml(kGood, "unit.yaml");
  REQUIRE(c.ok());
  CHECK(c->unit == "X");
  CHECK(c->lidar.unit == "X");
  CHECK(c->lidar.k == Approx(0.1));
  CHECK(c->lidar.b == Approx(1.0));
  CHECK(c->lidar.sigma_reading_cm(2750) == Approx(2.5));
  CHECK(c->angle.sigma_at(2750) == Approx(0.003));
  CHECK(c->weak_return_rate == Approx(0.05));
  CHECK(c->servo_zero_step == 2040);
}

TEST_CASE("sensors: characterization errors name the file and the key") {
  CHECK(error_of(with(kGood, "k: 0.1, ", "")) == "unit.yaml:2: lidar.k: missing");
  CHECK_THAT(error_of(with(kGood, "[5000, 2.0]", "[400, 2.0]")),
             Catch::StartsWith("unit.yaml:2: lidar.sigma_cm"));
  CHECK_THAT(error_of(with(kGood, "weak_return_rate: 0.05", "weak_return_rate: 2")),
             Catch::StartsWith("unit.yaml:2: lidar.weak_return_rate: must be in [0, 1]"));
  CHECK_THAT(error_of(with(kGood, "[5000, 0.002]", "[5000, -0.002]")),
             Catch::StartsWith("unit.yaml:3: angle.sigma_rad[1][1]: must be > 0"));
  CHECK(error_of(with(kGood, "angle: {sigma_rad: [[500, 0.004], [5000, 0.002]]}\n", "")) ==
        "unit.yaml: angle: missing");
  CHECK_THAT(error_of(with(kGood, "zero_step: 2040", "zero_step: 5000")),
             Catch::StartsWith("unit.yaml:4: servo.zero_step: must be in [0, 4095]"));
  CHECK_THAT(error_of(with(kGood, "zero_step: 2040", "zero_step: 2040.5")),
             Catch::Contains("whole encoder step"));
  CHECK_THAT(error_of(kGood + "camera: {}\n"),
             Catch::StartsWith("unit.yaml:5: camera: unknown key"));
  CHECK_THAT(error_of("[1, 2]"), Catch::StartsWith("unit.yaml:1: (top level): expected a map"));
}

TEST_CASE("sensors: the thesis units are the embedded files of configs/sensors") {
  for (const auto& unit : thesis_units()) {
    auto embedded = thesis_characterization(unit);
    REQUIRE(embedded.ok());
    auto on_disk = load_characterization(std::string(SWARMLOC_SOURCE_DIR) +
                                         "/configs/sensors/thesis-" + unit + ".yaml");
    REQUIRE(on_disk.ok());
    CHECK(embedded->unit == unit);
    CHECK(embedded->lidar.k == on_disk->lidar.k);
    CHECK(embedded->lidar.b == on_disk->lidar.b);
    CHECK(embedded->lidar.sigma_cm == on_disk->lidar.sigma_cm);
    CHECK(embedded->angle.sigma_rad == on_disk->angle.sigma_rad);
    CHECK(embedded->weak_return_rate == on_disk->weak_return_rate);
    CHECK(embedded->servo_zero_step == on_disk->servo_zero_step);
  }
  CHECK(thesis_characterization("thesis-S2")->unit == "S2");
  auto unknown = thesis_characterization("S3");
  REQUIRE_FALSE(unknown.ok());
  CHECK(unknown.error().kind == swarmloc::hal::ErrorKind::not_found);
}

TEST_CASE("sensors: the thesis units follow chapter 3") {
  const auto s1 = thesis_characterization("S1").value();
  const auto s2 = thesis_characterization("S2").value();
  // §3.4.2.1: f1(x) = 0.1007x + 2.6578, f2(x) = 0.1004x − 1.1067.
  CHECK(s1.lidar.k == Approx(0.1007));
  CHECK(s1.lidar.b == Approx(2.6578));
  CHECK(s2.lidar.k == Approx(0.1004));
  CHECK(s2.lidar.b == Approx(-1.1067));
  // §3.4.2.2: zero readings at steps 2037 and 2052.
  CHECK(s1.servo_zero_step == 2037);
  CHECK(s2.servo_zero_step == 2052);
  // Fig. 3.16 as described: minimum near 1014.4 mm, local maxima near 4062.4, 6196 and
  // 8634.4 mm, Sensor 2 below Sensor 1.
  for (const auto* c : {&s1, &s2}) {
    const auto& l = c->lidar;
    CHECK(l.sigma_reading_cm(1014.4) < l.sigma_reading_cm(709.6));
    CHECK(l.sigma_reading_cm(1014.4) < l.sigma_reading_cm(2033.0));
    for (double peak : {4062.4, 6196.0, 8634.4}) {
      CHECK(l.sigma_reading_cm(peak) > l.sigma_reading_cm(peak - 1000.0));
      CHECK(l.sigma_reading_cm(peak) > l.sigma_reading_cm(peak + 1000.0));
    }
  }
  for (double d = 404.8; d <= 10158.4; d += 304.8)
    CHECK(s1.lidar.sigma_mm(d) > s2.lidar.sigma_mm(d));
  // Fig. 3.20: beyond 500 mm at most about 0.003 rad for both units.
  for (double d = 609.6; d <= 10000.0; d += 250.0) {
    CHECK(s1.angle.sigma_at(d) <= 0.0030);
    CHECK(s2.angle.sigma_at(d) <= 0.0030);
  }
}
