#include <catch2/catch.hpp>

#include <random>

#include "swarmloc/estimation/calibration.hpp"
#include "swarmloc/estimation/chi2.hpp"

using namespace swarmloc;
using namespace swarmloc::estimation;

namespace {
// The landmark on a 609.6 mm tile grid in front of the unit (thesis §3.4.3 / Fig. 3.18).
std::vector<CalibrationPoint> layout(const geometry::Pose2& truth, std::mt19937* rng,
                                     int repeats = 1, double sr = 25.0, double st = 0.002) {
  std::vector<CalibrationPoint> pts;
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int i = 1; i <= 4; ++i)
    for (int j = -2; j <= 2; ++j)
      for (int r = 0; r < repeats; ++r) {
        const Eigen::Vector2d x{truth.x_mm + 609.6 * i, truth.y_mm + 609.6 * j};
        auto z = geometry::world_to_polar(truth, x);
        if (rng) {
          z.rho_mm += sr * n01(*rng);
          z.theta_rad += st * n01(*rng);
        }
        pts.push_back({x, {z.rho_mm, z.theta_rad, sr, st}});
      }
  return pts;
}
}  // namespace

TEST_CASE("calibration recovers an exact pose from a rough guess and stops when converged") {
  const geometry::Pose2 truth{-91.6, -104.2, -0.0074};  // Table 5.1, trial 1, Sensor 1
  const auto pts = layout(truth, nullptr);
  auto r = calibrate_sensor_pose(pts, {-100.0, -100.0, 0.0});  // the tile-based approximation
  REQUIRE(r.ok());
  CHECK(r->pose.mean.x_mm == Approx(truth.x_mm).margin(1e-6));
  CHECK(r->pose.mean.y_mm == Approx(truth.y_mm).margin(1e-6));
  CHECK(r->pose.mean.phi_rad == Approx(truth.phi_rad).margin(1e-9));
  CHECK(r->iterations < 10);
  CHECK(r->cost < 1e-9);
  REQUIRE(r->residuals.size() == pts.size());
  for (const auto& e : r->residuals) CHECK(std::abs(e.rho_mm) < 1e-6);
}

TEST_CASE("calibration converges from a guess half a metre and a radian off") {
  const geometry::Pose2 truth{300.0, -200.0, 0.4};
  auto r = calibrate_sensor_pose(layout(truth, nullptr), {800.0, 300.0, -0.6});
  REQUIRE(r.ok());
  CHECK(r->pose.mean.x_mm == Approx(300.0).margin(1e-6));
  CHECK(r->pose.mean.phi_rad == Approx(0.4).margin(1e-9));
}

TEST_CASE("calibration covariance is consistent with Monte-Carlo errors") {
  std::mt19937 rng(21);
  const geometry::Pose2 truth{-92.5, -96.4, -0.0100};
  double sum = 0.0;
  double cost = 0.0;
  const int trials = 400;
  std::size_t n = 0;
  for (int t = 0; t < trials; ++t) {
    const auto pts = layout(truth, &rng);
    n = pts.size();
    auto r = calibrate_sensor_pose(pts, {-100.0, -100.0, 0.0});
    REQUIRE(r.ok());
    sum += geometry::nees(r->pose, truth);
    cost += r->cost;
  }
  CHECK(sum / trials == Approx(3.0).margin(0.35));
  // Q is χ² with 2N − 3 degrees of freedom.
  CHECK(cost / trials == Approx(2.0 * static_cast<double>(n) - 3.0).epsilon(0.05));
}

TEST_CASE("a degenerate calibration layout is reported, not solved") {
  const geometry::Pose2 truth{0.0, 0.0, 0.0};
  // Every reading at one landmark position (the thesis takes 100 per position): φ and the
  // cross-range position trade off exactly.
  std::vector<CalibrationPoint> line;
  for (int i = 1; i <= 5; ++i) {
    const Eigen::Vector2d x{609.6 * 3, 0.0};
    const auto z = geometry::world_to_polar(truth, x);
    line.push_back({x, {z.rho_mm, z.theta_rad, 25.0, 0.002}});
  }
  auto r = calibrate_sensor_pose(line, {10.0, 10.0, 0.01});
  REQUIRE_FALSE(r.ok());
  CHECK_THAT(r.error().message, Catch::Contains("degenerate calibration layout"));

  auto one = calibrate_sensor_pose(std::span(line).first(1), {0.0, 0.0, 0.0});
  REQUIRE_FALSE(one.ok());
  CHECK_THAT(one.error().message, Catch::Contains("at least 2"));

  auto at_sensor = layout(truth, nullptr);
  at_sensor[1].landmark_mm = {0.0, 0.0};
  auto s = calibrate_sensor_pose(at_sensor, {0.0, 0.0, 0.0});
  REQUIRE_FALSE(s.ok());
  CHECK_THAT(s.error().message, Catch::Contains("points[1]"));

  auto bad_sigma = layout(truth, nullptr);
  bad_sigma[3].z.sigma_theta_rad = 0.0;
  auto b = calibrate_sensor_pose(bad_sigma, {0.0, 0.0, 0.0});
  REQUIRE_FALSE(b.ok());
  CHECK_THAT(b.error().message, Catch::Contains("points[3].sigma_theta"));
}

TEST_CASE("calibration that cannot converge in the allowed iterations says so") {
  const geometry::Pose2 truth{300.0, -200.0, 0.4};
  CalibrationOptions opt;
  opt.max_iterations = 1;
  auto r = calibrate_sensor_pose(layout(truth, nullptr), {800.0, 300.0, -0.6}, opt);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == hal::ErrorKind::timeout);
  CHECK_THAT(r.error().message, Catch::Contains("did not converge in 1 iterations"));
}

TEST_CASE("chi-square tail probabilities match tabulated values") {
  // χ² tables: P(χ²_37 ≥ 52.19) = 0.05, P(χ²_1 ≥ 3.841) = 0.05, P(χ²_10 ≥ 29.59) = 0.001.
  CHECK(chi2_upper_tail(52.192, 37) == Approx(0.05).epsilon(1e-3));
  CHECK(chi2_upper_tail(3.8415, 1) == Approx(0.05).epsilon(1e-3));
  CHECK(chi2_upper_tail(29.588, 10) == Approx(0.001).epsilon(1e-3));
  CHECK(chi2_upper_tail(0.0, 5) == 1.0);
  // Far in the tail the digits survive (1 − P would be 0).
  const double tiny = chi2_upper_tail(400.0, 37);
  CHECK(tiny > 0.0);
  CHECK(tiny < 1e-50);
  CHECK(gamma_p(3.0, 2.0) + gamma_q(3.0, 2.0) == Approx(1.0));
}

TEST_CASE("honest calibration readings pass the chi-square test") {
  std::mt19937 rng(5);
  const geometry::Pose2 truth{-92.5, -96.4, -0.0100};
  const auto pts = layout(truth, &rng, 2);
  auto r = calibrate_sensor_pose(pts, {-100.0, -100.0, 0.0});
  REQUIRE(r.ok());
  const auto fit = test_calibration_fit(pts, {-100.0, -100.0, 0.0}, {}, *r);
  CHECK(fit.dof == 77);
  CHECK(fit.consistent);
  CHECK(fit.p_value > 1e-3);
  CHECK(fit.cost_rho + fit.cost_theta == Approx(fit.cost).epsilon(1e-9));
  CHECK(fit.likely_cause.empty());
}

TEST_CASE("calibration readings in the wrong unit fail the chi-square test and say which") {
  std::mt19937 rng(7);
  const geometry::Pose2 truth{-92.5, -96.4, -0.0100};
  const geometry::Pose2 guess{-100.0, -100.0, 0.0};
  auto check_cause = [&](std::vector<CalibrationPoint> pts, const std::string& cause) {
    auto r = calibrate_sensor_pose(pts, guess);
    REQUIRE(r.ok());  // it converges: only the χ² test can tell
    const auto fit = test_calibration_fit(pts, guess, {}, *r);
    CHECK_FALSE(fit.consistent);
    CHECK(fit.p_value < 1e-100);
    CHECK_THAT(fit.likely_cause, Catch::Contains(cause));
  };
  SECTION("theta in degrees") {
    auto pts = layout(truth, &rng);
    for (auto& p : pts) p.z.theta_rad *= 180.0 / geometry::kPi;
    check_cause(pts, "theta looks like degrees");
  }
  SECTION("rho in metres") {
    auto pts = layout(truth, &rng);
    for (auto& p : pts) p.z.rho_mm /= 1000.0;
    check_cause(pts, "rho looks like metres");
  }
  SECTION("one landmark misplaced by a tile") {
    auto pts = layout(truth, &rng);
    pts[3].landmark_mm.x() += 609.6;
    check_cause(pts, "points[3] alone contributes");
  }
  SECTION("sigma five times too small") {
    auto pts = layout(truth, &rng);
    for (auto& p : pts) p.z.sigma_rho_mm /= 5.0, p.z.sigma_theta_rad /= 5.0;
    auto r = calibrate_sensor_pose(pts, guess);
    REQUIRE(r.ok());
    const auto fit = test_calibration_fit(pts, guess, {}, *r);
    CHECK_FALSE(fit.consistent);
    CHECK_THAT(fit.likely_cause, Catch::Contains("sigma's are too small"));
  }
}
