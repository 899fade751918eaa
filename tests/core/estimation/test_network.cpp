#include <catch2/catch.hpp>

#include <Eigen/LU>

#include <cmath>
#include <numbers>
#include <random>

#include "swarmloc/estimation/network.hpp"
#include "swarmloc/estimation/thesis.hpp"
#include "swarmloc/estimation/validate.hpp"

using namespace swarmloc;
using namespace swarmloc::estimation;

namespace {

struct World {
  std::vector<geometry::Pose2> truth;  // units
  std::vector<Eigen::Vector2d> landmarks;
  Problem problem;

  std::uint32_t add_unit(const std::string& id, geometry::Pose2 p, bool known) {
    truth.push_back(p);
    UnitSpec u{id, std::nullopt};
    if (known) u.pose = geometry::PoseGaussian{p, Eigen::Matrix3d::Zero()};
    problem.units.push_back(u);
    return static_cast<std::uint32_t>(truth.size() - 1);
  }
  // Noise-free unless rng is given.
  void measure(std::uint32_t from, std::uint32_t to, double sr = 20.0, double st = 0.002,
               std::mt19937* rng = nullptr) {
    const Eigen::Vector2d target =
        problem.is_landmark(to) ? landmarks[to - problem.units.size()] : truth[to].position();
    auto z = geometry::world_to_polar(truth[from], target);
    if (rng) {
      std::normal_distribution<double> n(0.0, 1.0);
      z.rho_mm += sr * n(*rng);
      z.theta_rad = geometry::wrap_angle(z.theta_rad + st * n(*rng));
    }
    problem.measurements.push_back({from, to, z.rho_mm, z.theta_rad, sr, st, 0.0});
  }
  void mutual(std::uint32_t a, std::uint32_t b) {
    measure(a, b);
    measure(b, a);
  }
};

// Fig. 3.1 (b): S1 and S4 known; S2 sees S1; S3 sees S1, S4 and S2; S5 sees only S3.
World fig_3_1() {
  World w;
  const auto s1 = w.add_unit("S1", {0.0, 0.0, 0.4}, true);
  const auto s2 = w.add_unit("S2", {2000.0, 500.0, 2.5}, false);
  const auto s3 = w.add_unit("S3", {2500.0, 2500.0, -2.0}, false);
  const auto s4 = w.add_unit("S4", {500.0, 4000.0, -0.9}, true);
  const auto s5 = w.add_unit("S5", {4500.0, 4000.0, 3.0}, false);
  w.mutual(s1, s2);
  w.mutual(s1, s3);
  w.mutual(s4, s3);
  w.mutual(s2, s3);
  w.mutual(s3, s5);
  return w;
}

}  // namespace

TEST_CASE("Fig. 3.1 network: S2 and S3 first with S3 improved by S2, then S5") {
  auto w = fig_3_1();
  REQUIRE(validate(w.problem).ok());
  NetworkTrace trace;
  const auto sol = solve_network(w.problem, {}, &trace);
  REQUIRE(trace.waves.size() == 2);
  CHECK(trace.waves[0] == std::vector<std::uint32_t>{1, 2});
  CHECK(trace.waves[1] == std::vector<std::uint32_t>{4});
  for (std::uint32_t i = 0; i < 5; ++i) {
    INFO("unit " << w.problem.units[i].id);
    REQUIRE(sol.units[i].resolution == Resolution::full_pose);
    CHECK(sol.units[i].pose.mean.x_mm == Approx(w.truth[i].x_mm).margin(1e-6));
    CHECK(sol.units[i].pose.mean.y_mm == Approx(w.truth[i].y_mm).margin(1e-6));
    CHECK(geometry::angle_diff(sol.units[i].pose.mean.phi_rad, w.truth[i].phi_rad) ==
          Approx(0.0).margin(1e-9));
  }
  // S3 used S2 as well: its covariance is smaller than without refinement within the wave.
  NetworkTrace plain_trace;
  const auto plain = solve_network(w.problem, {.refine_within_wave = false}, &plain_trace);
  CHECK(plain.units[2].pose.cov.trace() > sol.units[2].pose.cov.trace());
  CHECK(plain.units[1].pose.cov == sol.units[1].pose.cov);  // S2 is visited first either way
}

TEST_CASE(
    "units without a usable path are unresolved and units never measuring get a position only") {
  auto w = fig_3_1();
  const auto s6 = w.add_unit("S6", {-2000.0, 0.0, 1.0}, false);  // seen by S1, measures nothing
  const auto s7 = w.add_unit("S7", {-4000.0, 0.0, 1.0}, false);  // seen only by S6
  const auto s8 = w.add_unit("S8", {0.0, -3000.0, 1.0}, false);  // measures S1, seen by none
  w.add_unit("S9", {9000.0, 9000.0, 0.0}, false);                // isolated
  w.measure(0, s6);
  w.measure(s6, s7);  // S6 has no pose: cannot place S7
  w.measure(s8, 0);
  const auto sol = solve_network(w.problem);
  CHECK(sol.units[s6].resolution == Resolution::position_only);
  CHECK(sol.units[s6].pose.mean.x_mm == Approx(-2000.0));
  CHECK(sol.units[s6].pose.cov(2, 2) == 0.0);
  CHECK(sol.units[s7].resolution == Resolution::unresolved);
  CHECK(sol.units[s8].resolution == Resolution::unresolved);
  CHECK(sol.units[8].resolution == Resolution::unresolved);
}

TEST_CASE("a position-only unit gets its orientation when a later posed unit is measured back") {
  auto w = fig_3_1();
  const auto s6 = w.add_unit("S6", {4000.0, 1000.0, 0.7}, false);
  w.measure(0, s6);  // S1 sees S6 (wave 1), S6 does not see S1
  w.mutual(1, s6);   // S2 (wave 1) and S6 see each other
  NetworkTrace trace;
  const auto sol = solve_network(w.problem, {.refine_within_wave = false}, &trace);
  REQUIRE(sol.units[s6].resolution == Resolution::full_pose);
  CHECK(sol.units[s6].pose.mean.phi_rad == Approx(0.7));
}

TEST_CASE("landmarks are placed from every posed unit that measured them") {
  auto w = fig_3_1();
  w.landmarks.push_back({1500.0, 1500.0});
  w.problem.landmarks.push_back({"L1"});
  w.landmarks.push_back({0.0, 0.0});
  w.problem.landmarks.push_back({"L2"});
  const auto l1 = static_cast<std::uint32_t>(w.problem.units.size());
  w.measure(0, l1);
  w.measure(4, l1);  // S5, posed in wave 2
  const auto sol = solve_network(w.problem);
  REQUIRE(sol.landmarks[0].resolution == Resolution::position_only);
  CHECK(sol.landmarks[0].position.mean.x() == Approx(1500.0));
  CHECK(sol.landmarks[0].position.mean.y() == Approx(1500.0));
  // Two views: less uncertain than S1's alone (eq. 4.41).
  const auto& m1 = w.problem.measurements[w.problem.measurements.size() - 2];
  const auto single = individual_position(
      *w.problem.units[0].pose, {m1.rho_mm, m1.theta_rad, m1.sigma_rho_mm, m1.sigma_theta_rad});
  CHECK(sol.landmarks[0].position.cov.determinant() < single.cov.determinant());
  CHECK(sol.landmarks[1].resolution == Resolution::unresolved);
}

TEST_CASE("a noise-free random network recovers the truth exactly") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(0.0, 20000.0);
  std::uniform_real_distribution<double> ang(-std::numbers::pi, std::numbers::pi);
  World w;
  const int n = 60;
  for (int i = 0; i < n; ++i)
    w.add_unit("U" + std::to_string(i), {pos(rng), pos(rng), ang(rng)}, i < 3);
  for (std::uint32_t a = 0; a < n; ++a)
    for (std::uint32_t b = a + 1; b < n; ++b)
      if ((w.truth[a].position() - w.truth[b].position()).norm() < 5000.0) w.mutual(a, b);
  const auto sol = solve_network(w.problem);
  int resolved = 0;
  for (int i = 0; i < n; ++i) {
    const auto& e = sol.units[static_cast<std::size_t>(i)];
    if (e.resolution != Resolution::full_pose) continue;
    ++resolved;
    CHECK((e.pose.mean.position() - w.truth[static_cast<std::size_t>(i)].position()).norm() < 1e-6);
    CHECK(std::abs(geometry::angle_diff(e.pose.mean.phi_rad,
                                        w.truth[static_cast<std::size_t>(i)].phi_rad)) < 1e-9);
  }
  CHECK(resolved > n / 2);
}

TEST_CASE("repeated measurements of one pair are merged before the scheme runs") {
  World w;
  w.add_unit("S1", {0.0, 0.0, 0.0}, true);
  w.add_unit("S2", {3000.0, 0.0, 3.0}, false);
  std::mt19937 rng(3);
  for (int i = 0; i < 100; ++i) {
    w.measure(0, 1, 25.0, 0.002, &rng);
    w.measure(1, 0, 25.0, 0.002, &rng);
  }
  World one;
  one.add_unit("S1", {0.0, 0.0, 0.0}, true);
  one.add_unit("S2", {3000.0, 0.0, 3.0}, false);
  one.measure(0, 1, 25.0, 0.002);
  one.measure(1, 0, 25.0, 0.002);
  const auto many = solve_network(w.problem);
  const auto single = solve_network(one.problem);
  // σ²/N: a hundred samples give a hundred times less variance.
  CHECK(many.units[1].pose.cov(2, 2) ==
        Approx(single.units[1].pose.cov(2, 2) / 100.0).epsilon(1e-6));
  CHECK(many.units[1].pose.cov.topLeftCorner<2, 2>().trace() ==
        Approx(single.units[1].pose.cov.topLeftCorner<2, 2>().trace() / 100.0).epsilon(1e-3));
}

namespace {
// Mean NEES of the thesis scheme where its independence assumptions hold, over `trials`.
template <class Trial>
double mean_nees(int trials, Trial&& trial) {
  double sum = 0.0;
  for (int t = 0; t < trials; ++t) sum += trial();
  return sum / trials;
}
}  // namespace

TEST_CASE("Monte-Carlo: inter-calibration covariances are consistent with the errors") {
  std::mt19937 rng(11);
  std::normal_distribution<double> n01(0.0, 1.0);
  const geometry::Pose2 truth_c{3000.0, 2000.0, 2.8};
  // The known unit itself is uncertain: its reported pose is drawn from its covariance.
  const geometry::Pose2 truth_k{0.0, 0.0, 0.3};
  const Eigen::Matrix3d pk = Eigen::Vector3d(100.0, 64.0, 1e-5).asDiagonal();
  const double sr = 25.0;
  const double st = 0.002;
  const double avg = mean_nees(4000, [&] {
    geometry::PoseGaussian k;
    k.mean = {truth_k.x_mm + 10.0 * n01(rng), truth_k.y_mm + 8.0 * n01(rng),
              truth_k.phi_rad + std::sqrt(1e-5) * n01(rng)};
    k.cov = pk;
    auto kc = geometry::world_to_polar(truth_k, truth_c.position());
    auto ck = geometry::world_to_polar(truth_c, truth_k.position());
    const Observation zkc{kc.rho_mm + sr * n01(rng), kc.theta_rad + st * n01(rng), sr, st};
    const Observation zck{ck.rho_mm + sr * n01(rng), ck.theta_rad + st * n01(rng), sr, st};
    return geometry::nees(inter_calibrate(k, zkc, zck), truth_c);
  });
  // 3 degrees of freedom; the standard error of the mean over 4000 trials is ≈ 0.04.
  CHECK(avg == Approx(3.0).margin(0.2));
}

TEST_CASE("Monte-Carlo: collaborative pose from three known units is consistent") {
  std::mt19937 rng(5);
  std::normal_distribution<double> n01(0.0, 1.0);
  World w;
  w.add_unit("K1", {0.0, 0.0, 0.3}, true);
  w.add_unit("K2", {5000.0, 0.0, 2.0}, true);
  w.add_unit("K3", {0.0, 4000.0, -1.0}, true);
  w.add_unit("C", {2000.0, 1500.0, -3.1}, false);
  const double avg = mean_nees(3000, [&] {
    w.problem.measurements.clear();
    for (std::uint32_t k = 0; k < 3; ++k) {
      w.measure(k, 3, 20.0, 0.002, &rng);
      w.measure(3, k, 30.0, 0.003, &rng);
    }
    const auto sol = solve_network(w.problem);
    return geometry::nees(sol.units[3].pose, w.truth[3]);
  });
  CHECK(avg == Approx(3.0).margin(0.25));
}

TEST_CASE("Monte-Carlo: individual landmark positions by eq. 4.35 are consistent") {
  std::mt19937 rng(9);
  std::normal_distribution<double> n01(0.0, 1.0);
  const geometry::Pose2 s{100.0, 200.0, 0.7};
  const Eigen::Vector2d truth{3000.0, 4000.0};
  const auto z0 = geometry::world_to_polar(s, truth);
  const double avg = mean_nees(4000, [&] {
    geometry::PoseGaussian sensor;
    sensor.mean = {s.x_mm + 5.0 * n01(rng), s.y_mm + 5.0 * n01(rng), s.phi_rad + 0.001 * n01(rng)};
    sensor.cov = Eigen::Vector3d(25.0, 25.0, 1e-6).asDiagonal();
    const Observation z{z0.rho_mm + 25.0 * n01(rng), z0.theta_rad + 0.002 * n01(rng), 25.0, 0.002};
    return geometry::nees(individual_position(sensor, z), truth);
  });
  CHECK(avg == Approx(2.0).margin(0.15));
}
