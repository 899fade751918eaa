// Cramér–Rao bound, fresh-noise Monte-Carlo, RMSE/√CRLB and NEES, checked against
// closed forms and against estimators whose answer is known.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "swarmloc/accuracy/accuracy.hpp"
#include "swarmloc/accuracy/networks.hpp"
#include "swarmloc/geometry/angle.hpp"

using namespace swarmloc;
using accuracy::Network;
using estimation::Resolution;

namespace {

// One exact unit K measuring one landmark N times.
Network single_landmark(int repeats, double sigma_phi = 0.0) {
  accuracy::NoiseModel noise;
  noise.sigma_rho_mm = 20.0;
  noise.sigma_theta_rad = 0.003;
  Network n = accuracy::shared_heading_network(sigma_phi, 1, repeats, noise);
  if (sigma_phi == 0.0) n.problem.units[0].pose->cov.setZero();  // exact anchor
  return n;
}

// The landmark estimate from polar conversion of the mean reading, with the exact first-order
// covariance: an estimator whose accuracy is known (at the bound for an exact unit).
accuracy::SolveFn polar_estimator(double cov_scale) {
  return [cov_scale](const estimation::Problem& p) -> hal::Result<estimation::Solution> {
    const auto& k = p.units[0].pose->mean;
    double rho = 0.0;
    double s = 0.0;
    double c = 0.0;
    for (const auto& m : p.measurements) {
      rho += m.rho_mm;
      s += std::sin(m.theta_rad);
      c += std::cos(m.theta_rad);
    }
    const double n = static_cast<double>(p.measurements.size());
    rho /= n;
    const double bearing = k.phi_rad + std::atan2(s, c);
    const auto& m0 = p.measurements[0];
    Eigen::Matrix2d j;
    j << std::cos(bearing), -rho * std::sin(bearing), std::sin(bearing), rho * std::cos(bearing);
    const Eigen::Matrix2d r = Eigen::Vector2d(m0.sigma_rho_mm * m0.sigma_rho_mm / n,
                                              m0.sigma_theta_rad * m0.sigma_theta_rad / n)
                                  .asDiagonal();
    estimation::Solution sol;
    sol.units.resize(1);
    sol.units[0].resolution = Resolution::full_pose;
    sol.units[0].pose.mean = k;
    sol.landmarks.resize(1);
    sol.landmarks[0].resolution = Resolution::position_only;
    sol.landmarks[0].position.mean =
        k.position() + rho * Eigen::Vector2d(std::cos(bearing), std::sin(bearing));
    sol.landmarks[0].position.cov = cov_scale * j * r * j.transpose();
    return sol;
  };
}

}  // namespace

TEST_CASE("chi-square quantiles match tables, small and large dof") {
  CHECK(accuracy::chi2_quantile(0.95, 1) == Approx(3.841459).epsilon(1e-6));
  CHECK(accuracy::chi2_quantile(0.975, 2) == Approx(7.377759).epsilon(1e-6));
  CHECK(accuracy::chi2_quantile(0.025, 10) == Approx(3.246973).epsilon(1e-6));
  CHECK(accuracy::chi2_quantile(0.025, 3) == Approx(0.2157953).epsilon(1e-5));
  // Wilson–Hilferty is accurate to ~1e-5 relative at 1000 dof.
  const double k = 1000.0;
  const double z = 1.959963985;
  const double wh = k * std::pow(1.0 - 2.0 / (9.0 * k) + z * std::sqrt(2.0 / (9.0 * k)), 3);
  CHECK(accuracy::chi2_quantile(0.975, k) == Approx(wh).epsilon(1e-4));
  CHECK(std::isnan(accuracy::chi2_quantile(1.5, 3)));
}

TEST_CASE("the bound of one range-bearing pair is sigma_rho radially and rho*sigma_theta across") {
  const Network n = single_landmark(1);
  auto bound = accuracy::cramer_rao_bound(n.problem, n.truth);
  REQUIRE(bound.ok());
  CHECK_FALSE(bound->units[0].is_state);  // exact anchor
  const auto& l = bound->landmarks[0];
  REQUIRE(l.is_state);
  CHECK(l.resolution == Resolution::position_only);
  const double rho = n.truth.landmarks[0].norm();
  CHECK(l.cov(0, 0) + l.cov(1, 1) == Approx(20.0 * 20.0 + rho * rho * 0.003 * 0.003).epsilon(1e-9));
}

TEST_CASE("a shared heading error does not average out over repeated bearings") {
  // Thesis model (eq. 4.35) adds σφ² to every bearing independently, so N repeats would shrink
  // it by N; the bound keeps ρ²σφ² whatever N is.
  const double sigma_phi = 0.01;
  const Network n = single_landmark(25, sigma_phi);
  auto bound = accuracy::cramer_rao_bound(n.problem, n.truth);
  REQUIRE(bound.ok());
  const double rho = n.truth.landmarks[0].norm();
  // K's position prior (1 mm per axis) adds its 2 mm² to the landmark's trace.
  const double expected =
      2.0 + 20.0 * 20.0 / 25.0 + rho * rho * (0.003 * 0.003 / 25.0 + sigma_phi * sigma_phi);
  const auto& l = bound->landmarks[0];
  CHECK(l.cov(0, 0) + l.cov(1, 1) == Approx(expected).epsilon(1e-6));
  CHECK(l.cov(0, 0) + l.cov(1, 1) > rho * rho * sigma_phi * sigma_phi);
  // The unit itself is a state (it has a prior), its heading bound stays σφ: bearings to an
  // unknown landmark carry no heading information.
  CHECK(bound->units[0].is_state);
  CHECK(std::sqrt(bound->units[0].cov(2, 2)) == Approx(sigma_phi).epsilon(1e-6));
}

TEST_CASE("the bound needs an anchor and a non-degenerate geometry") {
  Network n = accuracy::fig31_network();
  for (auto& u : n.problem.units) u.pose.reset();
  auto none = accuracy::cramer_rao_bound(n.problem, n.truth);
  REQUIRE_FALSE(none.ok());
  CHECK(none.error().message.find("no known unit") != std::string::npos);
  Network m = accuracy::fig31_network();
  m.truth.units.pop_back();
  CHECK_FALSE(accuracy::cramer_rao_bound(m.problem, m.truth).ok());
}

TEST_CASE("fresh draws scatter around the truth with the stated sigma, priors included") {
  Network n = single_landmark(1, 0.02);
  std::mt19937_64 rng(5);
  double sum = 0.0;
  double sum_sq = 0.0;
  double phi_sq = 0.0;
  const double rho = n.truth.landmarks[0].norm();
  const int draws = 4000;
  for (int i = 0; i < draws; ++i) {
    const auto p = accuracy::sample_problem(n.problem, n.truth, rng);
    const double e = p.measurements[0].rho_mm - rho;
    sum += e;
    sum_sq += e * e;
    const double dphi =
        geometry::angle_diff(p.units[0].pose->mean.phi_rad, n.truth.units[0].phi_rad);
    phi_sq += dphi * dphi;
    CHECK(std::abs(p.units[0].pose->mean.x_mm) < 6.0);  // 1 mm position prior
  }
  CHECK(std::abs(sum / draws) < 4 * 20.0 / std::sqrt(draws));
  CHECK(std::sqrt(sum_sq / draws) == Approx(20.0).epsilon(0.05));
  CHECK(std::sqrt(phi_sq / draws) == Approx(0.02).epsilon(0.05));
}

TEST_CASE("outliers are injected at the requested rate, as long misses and 1 cm returns") {
  const Network n = accuracy::fig31_network(accuracy::NoiseModel{25.0, 0.002, 50});
  std::mt19937_64 rng(9);
  accuracy::OutlierModel out;
  out.fraction = 0.05;
  const auto p = accuracy::sample_problem(n.problem, n.truth, rng, out);
  int weak = 0;
  int missed = 0;
  for (std::size_t k = 0; k < p.measurements.size(); ++k) {
    const double e = p.measurements[k].rho_mm - n.problem.measurements[k].rho_mm;
    if (p.measurements[k].rho_mm == 63.0) ++weak;
    if (e > 400.0) ++missed;
  }
  const double total = static_cast<double>(p.measurements.size());  // 600
  CHECK((weak + missed) / total == Approx(0.05).margin(0.025));
  CHECK(weak > 0);
  CHECK(missed > 0);
}

TEST_CASE(
    "an estimator at the bound scores ratio 1 and NEES 2, an overconfident one fails the band") {
  const Network n = single_landmark(4);
  accuracy::MonteCarloOptions o;
  o.trials = 2000;
  o.seed = 17;
  auto good = accuracy::run_monte_carlo(n.problem, n.truth, polar_estimator(1.0), o);
  REQUIRE(good.ok());
  REQUIRE(good->nodes.size() == 1);
  const auto& s = good->nodes[0];
  CHECK(s.id == "L1");
  CHECK(s.trials_resolved == 2000);
  CHECK(s.ratio_position == Approx(1.0).margin(0.05));
  CHECK(s.nees_dof == 2);
  CHECK(s.nees_mean == Approx(2.0).margin(0.15));
  CHECK(s.nees_low < 2.0);
  CHECK(s.nees_high > 2.0);
  CHECK(good->nodes_nees_in_band == 1);
  CHECK(good->nees_per_dof_ci_low < 1.0);
  CHECK(good->nees_per_dof_ci_high > 1.0);
  CHECK(good->nees_per_dof_ci_high - good->nees_per_dof_ci_low < 0.15);
  CHECK(good->ratio_position == Approx(s.ratio_position));

  auto over = accuracy::run_monte_carlo(n.problem, n.truth, polar_estimator(0.25), o);
  REQUIRE(over.ok());
  CHECK(over->nodes[0].nees_mean == Approx(8.0).margin(0.6));
  CHECK(over->nodes_nees_in_band == 0);
  CHECK(over->nees_per_dof_ci_low > 3.0);
  CHECK(over->nodes[0].ratio_position == Approx(1.0).margin(0.05));  // same error, wrong claim

  const auto j = accuracy::report_to_json(*good);
  CHECK(j.at("network").at("ratio_position").get<double>() == Approx(s.ratio_position));
  CHECK(j.at("nodes").at(0).at("nees_band_95").size() == 2);
}

TEST_CASE("failing trials are counted, all failing is an error") {
  const Network n = single_landmark(1);
  accuracy::MonteCarloOptions o;
  o.trials = 10;
  int calls = 0;
  auto flaky = [&](const estimation::Problem& p) -> hal::Result<estimation::Solution> {
    if (calls++ % 2 == 0) return hal::make_error(hal::ErrorKind::protocol, "odd failure");
    return polar_estimator(1.0)(p);
  };
  auto r = accuracy::run_monte_carlo(n.problem, n.truth, flaky, o);
  REQUIRE(r.ok());
  CHECK(r->failed_trials == 5);
  CHECK(r->nodes[0].trials_resolved == 5);
  auto never = [](const estimation::Problem&) -> hal::Result<estimation::Solution> {
    return hal::make_error(hal::ErrorKind::protocol, "always");
  };
  auto all = accuracy::run_monte_carlo(n.problem, n.truth, never, o);
  REQUIRE_FALSE(all.ok());
  CHECK(all.error().message.find("always") != std::string::npos);
}

TEST_CASE("truth.json is matched by id and every bad field is named") {
  const Network n = accuracy::fig31_network();
  const auto j = accuracy::truth_to_json(n.truth, n.problem);
  auto back = accuracy::truth_from_json(j, n.problem);
  REQUIRE(back.ok());
  CHECK(back->units[4].x_mm == 6000.0);
  // Known units may be left out: their given pose is the truth.
  auto partial = accuracy::parse_truth(
      R"({"units": [{"id": "S2", "pose": {"x": 2000, "y": 1500, "phi": -2.0}},
                    {"id": "S3", "pose": {"x": 3500, "y": -500, "phi": 2.5}},
                    {"id": "S5", "pose": {"x": 6000, "y": -2000, "phi": 1.2}}]})",
      n.problem);
  REQUIRE(partial.ok());
  CHECK(partial->units[3].x_mm == 5000.0);
  auto missing = accuracy::parse_truth(R"({"units": []})", n.problem);
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().message.find("S2") != std::string::npos);
  auto bad_phi = accuracy::parse_truth(
      R"({"units": [{"id": "S2", "pose": {"x": 1, "y": 2, "phi": "north"}}]})", n.problem);
  REQUIRE_FALSE(bad_phi.ok());
  CHECK(bad_phi.error().message == "truth.units[0].pose.phi: expected a number");
  auto unknown = accuracy::parse_truth(R"({"units": [{"id": "S9", "pose": {}}]})", n.problem);
  REQUIRE_FALSE(unknown.ok());
  CHECK(unknown.error().message.find("S9") != std::string::npos);
  CHECK_FALSE(accuracy::parse_truth(R"({"unit": []})", n.problem).ok());
  CHECK_FALSE(accuracy::parse_truth("not json", n.problem).ok());
}

TEST_CASE("reference networks are resolvable and sized as documented") {
  const Network r = accuracy::random_network(50, 4);
  CHECK(r.problem.units.size() == 50);
  auto bound = accuracy::cramer_rao_bound(r.problem, r.truth);
  REQUIRE(bound.ok());
  for (const auto& b : bound->units) CHECK(b.resolution == Resolution::full_pose);
  const Network g = accuracy::grid_network(40, 25, 2000.0, 65, 1);
  CHECK(g.problem.units.size() == 1000);
  CHECK(g.problem.measurements.size() == 4000);
}
