#include <catch2/catch.hpp>

#include <Eigen/LU>

#include <array>
#include <cmath>

#include "swarmloc/estimation/thesis.hpp"
#include "thesis_tables.hpp"

using namespace swarmloc;
using namespace swarmloc::estimation;
using geometry::kPi;

namespace {
geometry::PoseGaussian exact(double x, double y, double phi) {
  geometry::PoseGaussian g;
  g.mean = {x, y, phi};
  return g;
}
}  // namespace

TEST_CASE("Table 5.4 N=1 rows: inter-calibrated pose of Sensor 2 matches to rounding") {
  for (const auto& r : thesis::kRows) {
    INFO("trial " << r.trial);
    const auto s1 = exact(r.s1_x, r.s1_y, r.s1_phi);
    const Observation k_to_c{r.rho_12, r.theta_12, thesis::kSigmaRho12, thesis::kSigmaTheta};
    const Observation c_to_k{r.rho_21, r.theta_21, thesis::sigma_rho_21(r), thesis::kSigmaTheta};
    // eq. 4.47 reproduces Table 5.5's merged range with the chosen σ's.
    CHECK(merge_ranges(r.rho_12, k_to_c.sigma_rho_mm, r.rho_21, c_to_k.sigma_rho_mm).rho_mm ==
          Approx(r.rho_m12).margin(1e-9));
    const auto s2 = inter_calibrate(s1, k_to_c, c_to_k);
    CHECK(s2.mean.x_mm == Approx(r.u).margin(thesis::position_tolerance_mm(r)));
    CHECK(s2.mean.y_mm == Approx(r.v).margin(thesis::position_tolerance_mm(r)));
    CHECK(geometry::angle_diff(s2.mean.phi_rad, r.phi) ==
          Approx(0.0).margin(thesis::kPhiTolerance));
  }
}

TEST_CASE("Table 5.2 trial 3 as printed does not reproduce Table 5.3 or 5.4") {
  const auto& r = thesis::kRows[2];
  const auto& truth = thesis::kTable53[2];
  // Corrected y = 1359.0: Table 5.3's range and θ<2,1> follow from the two calibrated poses.
  const auto fixed = geometry::world_to_polar({r.s2_x, r.s2_y, r.s2_phi}, {r.s1_x, r.s1_y});
  CHECK(fixed.rho_mm == Approx(truth.rho).margin(0.15));
  CHECK(fixed.theta_rad == Approx(truth.theta_21).margin(1.5e-4));
  // As printed (1539.0) the range is 52 mm off and the inter-calibrated v 180 mm off.
  const auto printed = geometry::world_to_polar({r.s2_x, r.s2_y, r.s2_phi},
                                                {r.s1_x, thesis::kTable52Trial3PrintedY});
  CHECK(std::abs(printed.rho_mm - truth.rho) > 50.0);
  const Observation k_to_c{r.rho_12, r.theta_12, thesis::kSigmaRho12, thesis::kSigmaTheta};
  const Observation c_to_k{r.rho_21, r.theta_21, thesis::sigma_rho_21(r), thesis::kSigmaTheta};
  const auto wrong =
      inter_calibrate(exact(r.s1_x, thesis::kTable52Trial3PrintedY, r.s1_phi), k_to_c, c_to_k);
  CHECK(std::abs(wrong.mean.y_mm - r.v) > 170.0);
}

TEST_CASE("individual position is eq. 4.18 for a known pose and eq. 4.35 for an uncertain one") {
  const Observation z{2000.0, 0.3, 10.0, 0.002};
  const auto known = exact(100.0, 200.0, 0.5);
  const auto x = individual_position(known, z);
  const double beta = 0.8;
  CHECK(x.mean.x() == Approx(100.0 + 2000.0 * std::cos(beta)));
  CHECK(x.mean.y() == Approx(200.0 + 2000.0 * std::sin(beta)));
  Eigen::Matrix2d Jg;
  Jg << std::cos(beta), -2000.0 * std::sin(beta), std::sin(beta), 2000.0 * std::cos(beta);
  const Eigen::Matrix2d expected = Jg * Eigen::Vector2d(100.0, 4e-6).asDiagonal() * Jg.transpose();
  CHECK((x.cov - expected).norm() < 1e-9 * expected.norm());

  auto uncertain = known;
  uncertain.cov = Eigen::Vector3d(25.0, 16.0, 1e-6).asDiagonal();
  const auto y = individual_position(uncertain, z);
  // eq. 4.35: σθ² + σφ² on the bearing, plus Σ_s.
  const Eigen::Matrix2d expected2 =
      Jg * Eigen::Vector2d(100.0, 4e-6 + 1e-6).asDiagonal() * Jg.transpose() +
      Eigen::Matrix2d(Eigen::Vector2d(25.0, 16.0).asDiagonal());
  CHECK((y.cov - expected2).norm() < 1e-9 * expected2.norm());
}

TEST_CASE("inter-calibration covariance blocks are eq. 4.48 and eq. 4.52") {
  auto k = exact(0.0, 0.0, 0.2);
  k.cov = Eigen::Vector3d(4.0, 9.0, 1e-6).asDiagonal();
  const Observation kc{3000.0, 0.1, 20.0, 0.002};
  const Observation ck{3010.0, -2.9, 30.0, 0.003};
  const auto c = inter_calibrate(k, kc, ck);
  const auto merged = merge_ranges(3000.0, 20.0, 3010.0, 30.0);
  CHECK(merged.var_mm2 == Approx(400.0 * 900.0 / 1300.0));
  const double beta = 0.3;
  Eigen::Matrix2d Jg;
  Jg << std::cos(beta), -merged.rho_mm * std::sin(beta), std::sin(beta),
      merged.rho_mm * std::cos(beta);
  const Eigen::Matrix2d pos =
      Jg * Eigen::Vector2d(merged.var_mm2, 4e-6 + 1e-6).asDiagonal() * Jg.transpose() +
      Eigen::Matrix2d(Eigen::Vector2d(4.0, 9.0).asDiagonal());
  CHECK((c.cov.topLeftCorner<2, 2>() - pos).norm() < 1e-9 * pos.norm());
  CHECK(c.cov(2, 2) == Approx(4e-6 + 1e-6 + 9e-6));
  CHECK(c.mean.phi_rad == Approx(geometry::wrap_angle(kPi + 0.2 + 0.1 + 2.9)));
}

TEST_CASE("collaborative pose fuses per-link estimates by eq. 4.54 and eq. 4.56") {
  // C at (1000, 1000, 2.0); three exact known units measure it and are measured back.
  const geometry::Pose2 truth{1000.0, 1000.0, 2.0};
  const std::array<geometry::Pose2, 3> known{
      {{0.0, 0.0, 0.3}, {3000.0, 0.0, 2.0}, {0.0, 2500.0, -1.0}}};
  std::vector<PairwiseLink> links;
  for (const auto& k : known) {
    const auto kc = geometry::world_to_polar(k, truth.position());
    const auto ck = geometry::world_to_polar(truth, k.position());
    links.push_back({exact(k.x_mm, k.y_mm, k.phi_rad),
                     {kc.rho_mm, kc.theta_rad, 10.0, 0.002},
                     Observation{ck.rho_mm, ck.theta_rad, 15.0, 0.003}});
  }
  const auto est = collaborative_pose(links);
  REQUIRE(est);
  CHECK(est->orientation_observed);
  CHECK(est->pose.mean.x_mm == Approx(1000.0));
  CHECK(est->pose.mean.y_mm == Approx(1000.0));
  CHECK(est->pose.mean.phi_rad == Approx(2.0));
  // eq. 4.56: each link has σ² = 0.002² + 0 + 0.003²; three of them.
  CHECK(est->pose.cov(2, 2) == Approx((4e-6 + 9e-6) / 3.0));
  // eq. 4.54: the information adds up.
  Eigen::Matrix2d info = Eigen::Matrix2d::Zero();
  for (const auto& l : links)
    info += inter_calibrate(l.known, l.k_to_c, *l.c_to_k).cov.topLeftCorner<2, 2>().inverse();
  CHECK((est->pose.cov.topLeftCorner<2, 2>() - info.inverse()).norm() < 1e-9);
}

TEST_CASE("a unit not measuring back gets a position only") {
  std::vector<PairwiseLink> links{{exact(0, 0, 0), {1000.0, 0.0, 10.0, 0.002}, std::nullopt}};
  const auto est = collaborative_pose(links);
  REQUIRE(est);
  CHECK_FALSE(est->orientation_observed);
  CHECK(est->pose.mean.x_mm == Approx(1000.0));
  CHECK(est->pose.cov(2, 2) == 0.0);
  CHECK_FALSE(collaborative_pose({}));
}

TEST_CASE("orientations straddling +-pi fuse to +-pi and not to 0") {
  // Two links whose φ estimates are π − 0.01 and −π + 0.01.
  const geometry::Pose2 truth{0.0, 0.0, kPi - 1e-9};
  std::vector<PairwiseLink> links;
  const std::array<geometry::Pose2, 2> known{{{2000.0, 0.0, 1.0}, {0.0, 2000.0, -0.5}}};
  const std::array<double, 2> skew{+0.01, -0.01};
  for (int i = 0; i < 2; ++i) {
    const auto kc = geometry::world_to_polar(known[static_cast<std::size_t>(i)], truth.position());
    const auto ck = geometry::world_to_polar(truth, known[static_cast<std::size_t>(i)].position());
    links.push_back(
        {exact(known[static_cast<std::size_t>(i)].x_mm, known[static_cast<std::size_t>(i)].y_mm,
               known[static_cast<std::size_t>(i)].phi_rad),
         {kc.rho_mm, kc.theta_rad, 10.0, 0.002},
         Observation{ck.rho_mm, ck.theta_rad + skew[static_cast<std::size_t>(i)], 10.0, 0.002}});
  }
  const auto est = collaborative_pose(links);
  REQUIRE(est);
  CHECK(std::abs(est->pose.mean.phi_rad) == Approx(kPi).margin(1e-6));
}

TEST_CASE("repeated measurements merge to the mean with sigma squared over N by eq. 3.5 and 3.6") {
  const std::array<Observation, 4> s{{{1000.0, 3.14, 10.0, 0.002},
                                      {1002.0, -3.14, 10.0, 0.002},
                                      {998.0, 3.13, 10.0, 0.002},
                                      {1004.0, -3.13, 10.0, 0.002}}};
  const auto m = merge_repeated(s);
  CHECK(m.rho_mm == Approx(1001.0));
  CHECK(m.sigma_rho_mm == Approx(10.0 / 2.0));
  CHECK(m.sigma_theta_rad == Approx(0.002 / 2.0));
  CHECK(std::abs(m.theta_rad) == Approx(kPi).margin(1e-9));  // the four straddle ±π
}
