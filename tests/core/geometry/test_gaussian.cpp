#include <catch2/catch.hpp>

#include <array>

#include "swarmloc/geometry/gaussian.hpp"

using namespace swarmloc::geometry;

TEST_CASE("fusing two Gaussians is the information-weighted mean of eq. 4.39") {
  Gaussian2 a{{0.0, 0.0}, Eigen::Vector2d(1.0, 4.0).asDiagonal()};
  Gaussian2 b{{2.0, 2.0}, Eigen::Vector2d(1.0, 1.0).asDiagonal()};
  const std::array<Gaussian2, 2> e{a, b};
  const auto f = fuse_gaussians(e);
  REQUIRE(f);
  CHECK(f->mean.x() == Approx(1.0));
  CHECK(f->mean.y() == Approx(2.0 * 1.0 / (0.25 + 1.0)));
  CHECK(f->cov(0, 0) == Approx(0.5));
  CHECK(f->cov(1, 1) == Approx(0.8));
  CHECK(f->cov(0, 1) == Approx(0.0).margin(1e-15));
}

TEST_CASE("fusing degenerate Gaussians fails instead of inventing information") {
  Gaussian2 line{{0.0, 0.0}, Eigen::Vector2d(1.0, -1e-3).asDiagonal()};
  const std::array<Gaussian2, 1> e{line};
  CHECK_FALSE(fuse_gaussians(e));
  CHECK_FALSE(fuse_gaussians({}));
}

TEST_CASE("an exact position dominates the fusion") {
  Gaussian2 a{{5.0, 5.0}, Eigen::Matrix2d::Identity()};
  Gaussian2 exact{{1.0, 2.0}, Eigen::Matrix2d::Zero()};
  const std::array<Gaussian2, 2> e{a, exact};
  const auto f = fuse_gaussians(e);
  REQUIRE(f);
  CHECK(f->mean == exact.mean);
}

TEST_CASE("covariance checks reject asymmetric and indefinite matrices") {
  Eigen::Matrix3d c = Eigen::Matrix3d::Identity();
  CHECK(is_covariance(c));
  c(0, 1) = 0.5;
  CHECK_FALSE(is_covariance(c));
  c(1, 0) = 0.5;
  CHECK(is_covariance(c));
  c(0, 1) = c(1, 0) = 2.0;
  CHECK_FALSE(is_covariance(c));
  CHECK(is_covariance(Eigen::Matrix3d::Zero().eval()));
}

TEST_CASE("NEES wraps the heading residual") {
  PoseGaussian g{{0.0, 0.0, 3.1}, Eigen::Vector3d(1.0, 1.0, 0.01).asDiagonal()};
  // Truth at −3.1 is 0.083 rad away across ±π, not 6.2 rad.
  const double n = nees(g, Pose2{0.0, 0.0, -3.1});
  CHECK(n == Approx(std::pow(2 * kPi - 6.2, 2) / 0.01));
}
