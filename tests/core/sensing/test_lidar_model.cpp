#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "swarmloc/sensing/interpolated_table.hpp"
#include "swarmloc/sensing/lidar_characterization.hpp"
#include "swarmloc/sensing/lidar_model.hpp"
#include "swarmloc/sensing/sensor_characterization.hpp"

using namespace swarmloc::sensing;

TEST_CASE("sensors: interpolated table is linear between points and flat outside") {
  auto t = InterpolatedTable::create({{1000, 2.0}, {2000, 4.0}, {4000, 3.0}});
  REQUIRE(t.ok());
  CHECK(t->at(1500) == Approx(3.0));
  CHECK(t->at(3000) == Approx(3.5));
  CHECK(t->at(2000) == Approx(4.0));
  CHECK(t->at(0) == Approx(2.0));
  CHECK(t->at(1e6) == Approx(3.0));
  CHECK(InterpolatedTable(2.5).at(-7) == 2.5);
}

TEST_CASE("sensors: interpolated table refuses unsorted, duplicate and non-finite points by name") {
  auto unsorted = InterpolatedTable::create({{2000, 1}, {1000, 1}}, "angular sigma");
  REQUIRE_FALSE(unsorted.ok());
  CHECK(unsorted.error().message.find("angular sigma") != std::string::npos);
  CHECK_FALSE(InterpolatedTable::create({{1000, 1}, {1000, 2}}).ok());
  CHECK_FALSE(InterpolatedTable::create({{1000, NAN}}).ok());
  CHECK_FALSE(InterpolatedTable::create({}).ok());
}

TEST_CASE("sensors: f and f^-1 of the thesis Sensor 1 model") {
  const LidarModel m = thesis_characterization("S1")->lidar;
  CHECK(m.reading_cm(1000) == Approx(0.1007 * 1000 + 2.6578));
  CHECK(m.to_mm(m.reading_cm(2345.6)) == Approx(2345.6));
  CHECK(m.to_mm(200) == Approx((200 - 2.6578) / 0.1007));
  // σ in mm is σ in cm scaled by df^-1/dx = 1/k.
  CHECK(m.sigma_mm(1014.4) == Approx(m.sigma_reading_cm(1014.4) / 0.1007));
  CHECK(thesis_characterization("S2")->lidar.b == Approx(-1.1067));
}

TEST_CASE(
    "sensors: N readings give mean (mu-b)/k and variance sigma^2/(k^2 N), rho adds the radius (eq. "
    "3.5)") {
  LidarModel m;
  m.k = 0.1;
  m.b = 2.0;
  m.sigma_cm = *InterpolatedTable::create({{0, 2.0}, {4000, 4.0}});
  const std::vector<double> readings{302, 303, 301, 302};  // mean 302 -> 3000 mm
  auto e = m.estimate(readings);
  REQUIRE(e.ok());
  CHECK(e->n == 4);
  CHECK(e->distance_mm == Approx(3000));
  const double s = 2.0 + 2.0 * 3000.0 / 4000.0;  // σ at the mapped mean: 3.5 cm
  CHECK(e->variance_mm2 == Approx(s * s / (0.01 * 4)));
  CHECK(e->sigma_mm() == Approx(s / 0.1 / 2));
  CHECK(e->rho_mm == Approx(3053));
  const std::vector<double> one{302};
  CHECK(m.estimate(one)->variance_mm2 == Approx(4 * e->variance_mm2));
  CHECK_FALSE(m.estimate({}).ok());
}

TEST_CASE("sensors: model YAML round-trips and bad files name the key") {
  const LidarModel m = thesis_characterization("S2")->lidar;
  auto back = lidar_model_from_yaml(to_yaml(m));
  REQUIRE(back.ok());
  CHECK(back->unit == "S2");
  CHECK(back->k == Approx(m.k));
  CHECK(back->b == Approx(m.b));
  CHECK(back->sigma_cm.points().size() == m.sigma_cm.points().size());
  CHECK(back->sigma_cm.at(5000) == Approx(m.sigma_cm.at(5000)).epsilon(1e-4));

  auto missing = lidar_model_from_yaml("k: 0.1\nsigma_cm: 2\n", "lidar-S9.yaml");
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().message.find("lidar-S9.yaml") != std::string::npos);
  CHECK(missing.error().message == "lidar-S9.yaml: b: missing");
  auto negk = lidar_model_from_yaml("k: -0.1\nb: 0\nsigma_cm: 2\n");
  REQUIRE_FALSE(negk.ok());
  CHECK(negk.error().message.find("yaml:1: k: must be > 0") != std::string::npos);
  auto badsig = lidar_model_from_yaml("k: 0.1\nb: 0\nsigma_cm: [[1000, 2], [500, 3]]\n");
  REQUIRE_FALSE(badsig.ok());
  CHECK(badsig.error().message.find("yaml:3: sigma_cm") != std::string::npos);
  CHECK(lidar_model_from_yaml("k: 0.1\nb: 0\nsigma_cm: 2.5\n")->sigma_cm.at(1234) == 2.5);
  auto unknown = lidar_model_from_yaml("k: 0.1\nb: 0\nsigma_cm: 2\nrate: 1\n", "l.yaml");
  REQUIRE_FALSE(unknown.ok());
  CHECK_THAT(unknown.error().message, Catch::StartsWith("l.yaml:4: rate: unknown key"));
}

namespace {

// A synthetic characterization with known k, b and σ(d), integer-cm readings like the LiDAR.
std::vector<CharacterizationSample> synthetic(double k, double b, double (*sigma)(double),
                                              int per_distance, unsigned seed, int weak_every = 0) {
  std::mt19937 rng(seed);
  std::vector<CharacterizationSample> out;
  int count = 0;
  for (int tile = 1; tile <= 33; ++tile) {
    const double d = 100.0 + 304.8 * tile;  // the thesis setup: 404.8 .. 10158.4 mm
    std::normal_distribution<double> n(0.0, sigma(d));
    for (int i = 0; i < per_distance; ++i) {
      if (weak_every && ++count % weak_every == 0) {
        out.push_back({d, 1.0, true});  // weak return
        continue;
      }
      out.push_back({d, std::round(k * d + b + n(rng)), true});
    }
  }
  return out;
}

double sigma_shape(double d) {
  return 2.0 + d / 2500.0;
}

}  // namespace

TEST_CASE("sensors: characterization recovers known k, b and sigma from synthetic data") {
  const auto samples = synthetic(0.1007, 2.6578, sigma_shape, 400, 42, 97);
  auto c = characterize(samples, {.unit = "S1"});
  REQUIRE(c.ok());
  CHECK(c->model.k == Approx(0.1007).margin(0.0003));
  CHECK(c->model.b == Approx(2.6578).margin(0.35));
  CHECK(c->model.unit == "S1");
  CHECK(c->distances.size() == 33);
  CHECK(c->invalid == samples.size() / 97);
  for (double d : {1014.4, 5000.0, 9000.0})
    CHECK(c->model.sigma_cm.at(d) == Approx(sigma_shape(d)).epsilon(0.12));
  double expected_ms = 0;  // mean square residual: σ² plus the 1/12 cm² of integer rounding
  for (int tile = 1; tile <= 33; ++tile)
    expected_ms += std::pow(sigma_shape(100.0 + 304.8 * tile), 2) + 1.0 / 12;
  CHECK(c->rms_residual_cm == Approx(std::sqrt(expected_ms / 33)).epsilon(0.05));
  for (const auto& d : c->distances) CHECK(std::fabs(d.residual_cm) < 1.0);
}

TEST_CASE("sensors: characterization needs two distances and a positive slope") {
  std::vector<CharacterizationSample> one{{1000, 103}, {1000, 104}};
  auto c = characterize(one);
  REQUIRE_FALSE(c.ok());
  CHECK(c.error().message.find("two or more") != std::string::npos);
  std::vector<CharacterizationSample> swapped{{100, 1000}, {100, 1001}, {200, 500}, {200, 501}};
  auto s = characterize(swapped);
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().message.find("swapped") != std::string::npos);
}

TEST_CASE("sensors: a constant integer reading keeps the rounding floor as sigma") {
  std::vector<CharacterizationSample> v;
  for (int i = 0; i < 10; ++i) {
    v.push_back({1000, 100});
    v.push_back({2000, 200});
  }
  auto c = characterize(v);
  REQUIRE(c.ok());
  CHECK(c->model.sigma_cm.at(1500) == Approx(1.0 / std::sqrt(12.0)));
}

TEST_CASE(
    "sensors: characterization CSV with header, comments, valid column, errors name the line") {
  std::istringstream in(
      "# recorded with swarmloc lidar read "
      "--record\ntrue_mm,reading_cm,valid\n404.8,43,1\n404.8,1,0\n\n709.6, 74 ,1\n");
  auto s = read_characterization_csv(in, "rec.csv");
  REQUIRE(s.ok());
  REQUIRE(s->size() == 3);
  CHECK((*s)[0].true_mm == Approx(404.8));
  CHECK_FALSE((*s)[1].valid);
  CHECK((*s)[2].reading_cm == 74);

  std::istringstream bare("1000,103\n2000,204\n");
  CHECK(read_characterization_csv(bare)->size() == 2);

  std::istringstream bad("true_mm,reading_cm\n1000,abc\n");
  auto e = read_characterization_csv(bad, "rec.csv");
  REQUIRE_FALSE(e.ok());
  CHECK(e.error().message.find("rec.csv:2") != std::string::npos);
  CHECK(e.error().message.find("abc") != std::string::npos);

  std::istringstream noheader("distance,x\n1,2\n");
  CHECK_FALSE(read_characterization_csv(noheader).ok());
  std::istringstream empty("# nothing\n");
  CHECK_FALSE(read_characterization_csv(empty).ok());
}

TEST_CASE("sensors: the characterization plot is written as SVG and PNG") {
  const auto samples = synthetic(0.1004, -1.1067, sigma_shape, 30, 3);
  auto c = characterize(samples, {.unit = "S2"});
  REQUIRE(c.ok());
  const std::string svg = characterization_svg(*c);
  CHECK(svg.rfind("<svg", 0) == 0);
  CHECK(svg.find("f(x) = 0.10") != std::string::npos);
  CHECK(svg.find("standard deviation") != std::string::npos);
  CHECK(std::count(svg.begin(), svg.end(), '\n') > 33 * 3);  // a box per distance

  const auto dir = std::filesystem::temp_directory_path();
  const auto png = dir / "swarmloc-test-lidar-plot.png";
  const auto svgf = dir / "swarmloc-test-lidar-plot.svg";
  REQUIRE(write_characterization_plot(*c, png).ok());
  REQUIRE(write_characterization_plot(*c, svgf).ok());
  std::ifstream f(png, std::ios::binary);
  char magic[4]{};
  f.read(magic, 4);
  CHECK(magic[1] == 'P');
  CHECK(magic[2] == 'N');
  CHECK(std::filesystem::file_size(svgf) == svg.size());
  std::filesystem::remove(png);
  std::filesystem::remove(svgf);
  auto bad = write_characterization_plot(*c, dir / "plot.gif");
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().message.find(".svg or .png") != std::string::npos);
}

TEST_CASE("sensors: characterization names a column given in the wrong unit") {
  auto error_for = [](double true_scale, double reading_scale) {
    auto samples = synthetic(0.1007, 2.6578, sigma_shape, 20, 7, 0);
    for (auto& s : samples) s.true_mm *= true_scale, s.reading_cm *= reading_scale;
    auto c = characterize(samples);
    REQUIRE_FALSE(c.ok());
    CHECK(c.error().kind == swarmloc::hal::ErrorKind::invalid_argument);
    return c.error().message;
  };
  CHECK_THAT(error_for(0.1, 1.0), Catch::Contains("true_mm looks like centimetres"));
  CHECK_THAT(error_for(0.1, 1.0), Catch::Contains("fitted k = 1.00"));
  CHECK_THAT(error_for(0.001, 1.0), Catch::Contains("true_mm looks like metres"));
  CHECK_THAT(error_for(1.0, 0.01), Catch::Contains("reading_cm looks like metres"));
  // The thesis units' slopes (0.0996..0.1007) are accepted, with room for another unit.
  auto ok = synthetic(0.08, 2.0, sigma_shape, 20, 7, 0);
  CHECK(characterize(ok).ok());
}
