#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "swarmloc/sensing/angular_sigma.hpp"
#include "swarmloc/sensing/sensor_characterization.hpp"

using namespace swarmloc::sensing;

TEST_CASE("angular sigma is interpolated by distance and held beyond the table") {
  const auto m = thesis_characterization("S1")->angle;
  REQUIRE(m.validate().ok());
  CHECK(m.sigma_at(1219.2) == Approx(0.0018));
  CHECK(m.sigma_at((1219.2 + 2438.4) / 2) == Approx(0.00185));
  CHECK(m.sigma_at(20000.0) == Approx(0.0030));  // end value holds
  // The text's bounds: at most ~0.003 rad from the first characterized tile to 8 m.
  for (double d = 609.6; d <= 8000.0; d += 250.0) CHECK(m.sigma_at(d) <= 0.0031);
}

TEST_CASE("repeated bearings give the circular mean and sigma squared over N by eq. 3.6") {
  const auto m = thesis_characterization("S2")->angle;
  const std::vector<double> t{3.1405, -3.1405, 3.1400, -3.1400};
  auto e = m.estimate(t, 2438.4);
  REQUIRE(e.ok());
  CHECK(std::abs(e->theta_rad) == Approx(M_PI).margin(1e-9));
  CHECK(e->sigma_rad() == Approx(0.0020 / 2.0));
  CHECK_FALSE(m.estimate({}, 1000.0).ok());
}

TEST_CASE("characterization computes sigma per distance from raw readings") {
  std::mt19937 rng(4);
  std::vector<AngularSample> samples;
  for (double d : {2000.0, 1000.0, 4000.0}) {
    std::normal_distribution<double> n(3.1, 0.001 * d / 1000.0);  // wraps past π at times
    AngularSample s{d, {}};
    for (int i = 0; i < 4000; ++i) s.theta_rad.push_back(std::remainder(n(rng), 2 * M_PI));
    samples.push_back(s);
  }
  auto m = characterize_angular("S1", samples);
  REQUIRE(m.ok());
  REQUIRE(m->sigma_rad.points().size() == 3);
  CHECK(m->sigma_rad.points()[0].x == 1000.0);  // sorted by distance
  CHECK(m->sigma_at(1000.0) == Approx(0.001).epsilon(0.05));
  CHECK(m->sigma_at(4000.0) == Approx(0.004).epsilon(0.05));
  std::vector<AngularSample> too_few{{1000.0, {0.1}}};
  CHECK_FALSE(characterize_angular("S1", too_few).ok());
}

TEST_CASE("angular sigma tables round-trip through YAML and bad ones name the key") {
  const auto m = thesis_characterization("S1")->angle;
  auto back = angular_sigma_from_yaml(to_yaml(m), "s1.yaml");
  REQUIRE(back.ok());
  CHECK(back->unit == "S1");
  CHECK(back->sigma_rad == m.sigma_rad);
  auto bad =
      angular_sigma_from_yaml("unit: S1\nsigma_rad: [[100, 0.002], [50, 0.003]]\n", "s1.yaml");
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("s1.yaml"));
  auto neg = angular_sigma_from_yaml("sigma_rad: [[100, -0.002]]\n", "s2.yaml");
  REQUIRE_FALSE(neg.ok());
  CHECK_THAT(neg.error().message, Catch::Contains("must be > 0"));
  auto missing = angular_sigma_from_yaml("unit: S1\n", "s3.yaml");
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().message == "s3.yaml: sigma_rad: missing");
}
