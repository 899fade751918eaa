// The estimator plugins against the Cramér–Rao bound, loaded by name through the
// plugin loader exactly as `swarmloc accuracy` and the base station load them.
//
// The ≥ 500-trial targets on the 50-unit network are hidden here ("[.slow]": run with
//   test_accuracy_plugins "[slow]") and measured by bench_joint; the default suite stays fast.
#include <yaml-cpp/yaml.h>
#include <catch2/catch.hpp>
#include <iostream>

#include "swarmloc/accuracy/accuracy.hpp"
#include "swarmloc/accuracy/networks.hpp"
#include "swarmloc/plugin_host/config.hpp"
#include "swarmloc/plugin_host/plugin.hpp"

using namespace swarmloc;
using accuracy::Network;

namespace {

struct Loaded {
  std::shared_ptr<plugin_host::Estimator> estimator;
  accuracy::SolveFn solve() const {
    auto e = estimator;
    return [e](const estimation::Problem& p) { return e->solve(p); };
  }
};

Loaded load(std::string_view name, std::string_view params = "{}") {
  auto e = plugin_host::Estimator::open(name, params);
  INFO((e ? std::string() : e.error().describe()));
  REQUIRE(e.ok());
  return {std::make_shared<plugin_host::Estimator>(std::move(e.value()))};
}

accuracy::Report monte_carlo(const Network& n, const Loaded& est, int trials, std::uint64_t seed,
                             double outliers = 0.0) {
  accuracy::MonteCarloOptions o;
  o.trials = trials;
  o.seed = seed;
  o.outliers.fraction = outliers;
  auto r = accuracy::run_monte_carlo(n.problem, n.truth, est.solve(), o);
  INFO((r ? std::string() : r.error().describe()));
  REQUIRE(r.ok());
  return std::move(r.value());
}

void print(std::string_view label, const accuracy::Report& r) {
  std::cout << label << ": RMSE/sqrt(CRLB) " << r.ratio_position << ", NEES/dof " << r.nees_per_dof
            << " (95 % chi2 band " << r.nees_per_dof_low << " .. " << r.nees_per_dof_high
            << ", trial-spread CI " << r.nees_per_dof_ci_low << " .. " << r.nees_per_dof_ci_high
            << "), " << r.nodes_nees_in_band << "/" << r.nodes.size() << " nodes in band, "
            << r.failed_trials << " failed"
            << (r.failed_trials > 0 ? " (" + r.first_failure + ")" : "") << "\n";
}

}  // namespace

TEST_CASE("joint reaches the Cramer-Rao bound and is consistent on the Fig. 3.1 network") {
  const Network n = accuracy::fig31_network();
  const auto r = monte_carlo(n, load("joint"), 400, 31);
  print("fig3.1 joint", r);
  CHECK(r.failed_trials == 0);
  CHECK(r.ratio_position > 0.9);
  CHECK(r.ratio_position < 1.08);
  CHECK(r.nees_per_dof > r.nees_per_dof_low * 0.97);
  CHECK(r.nees_per_dof < r.nees_per_dof_high * 1.03);
  for (const auto& s : r.nodes) {
    INFO(s.id);
    CHECK(s.trials_resolved == 400);
    CHECK(s.ratio_position < 1.15);
    CHECK(s.ratio_phi < 1.15);
  }
}

TEST_CASE("joint keeps a shared heading error shared: consistent where repeats cannot help") {
  // K's heading is known to 0.01 rad; 3 landmarks × 10 repeated bearings share that error.
  const Network n = accuracy::shared_heading_network(0.01, 3, 10);
  const auto r = monte_carlo(n, load("joint"), 400, 5);
  print("shared heading joint", r);
  CHECK(r.ratio_position == Approx(1.0).margin(0.08));
  // The landmark errors are nearly one shared error, so the pooled band (which assumes
  // independent nodes) is too narrow; each node's own mean NEES is a valid check (trials are
  // independent): ±15 % is about 3 standard errors at 400 trials.
  for (const auto& s : r.nodes) {
    INFO(s.id);
    CHECK(s.nees_mean > 0.85 * s.nees_dof);
    CHECK(s.nees_mean < 1.15 * s.nees_dof);
  }
}

TEST_CASE("robust joint with 5 % outliers stays within 1.2x of its outlier-free RMSE") {
  const Network n = accuracy::fig31_network(accuracy::NoiseModel{25.0, 0.002, 5});
  const auto clean = monte_carlo(n, load("joint"), 200, 8);
  const auto robust = monte_carlo(n, load("joint", R"({"loss": "cauchy"})"), 200, 8, 0.05);
  const auto plain = monte_carlo(n, load("joint"), 200, 8, 0.05);
  std::cout << "fig3.1 x5, 5 % outliers: clean " << clean.rmse_position_mm << " mm, cauchy "
            << robust.rmse_position_mm << " mm, least squares " << plain.rmse_position_mm
            << " mm\n";
  CHECK(robust.rmse_position_mm < 1.2 * clean.rmse_position_mm);
  CHECK(plain.rmse_position_mm > 2.0 * clean.rmse_position_mm);
}

TEST_CASE("the plugin is swapped through config with no rebuild of the rest") {
  const Network n = accuracy::fig31_network();
  std::mt19937_64 rng(1);
  const auto problem = accuracy::sample_problem(n.problem, n.truth, rng);
  for (const char* yaml : {"estimator: {plugin: joint, params: {loss: huber, loss_scale: 2.5}}",
                           "estimator: {plugin: tracker, params: {gate: 16}}",
                           "estimator: {plugin: smoother, params: {loss: huber}}"}) {
    INFO(yaml);
    auto selection = plugin_host::estimator_selection_from_yaml(YAML::Load(yaml), "base.yaml");
    REQUIRE(selection.ok());
    auto e = plugin_host::Estimator::open(selection->plugin, selection->params_json);
    INFO((e ? std::string() : e.error().describe()));
    REQUIRE(e.ok());
    CHECK(e->name() == selection->plugin);
    auto solution = e->solve(problem);
    INFO((solution ? std::string() : solution.error().describe()));
    REQUIRE(solution.ok());
    const auto& s5 = solution->units[4];
    CHECK(s5.resolution == estimation::Resolution::full_pose);
    CHECK(std::hypot(s5.pose.mean.x_mm - 6000.0, s5.pose.mean.y_mm + 2000.0) < 200.0);
  }
  auto bad = plugin_host::estimator_selection_from_yaml(
      YAML::Load("estimator: {plugin: joint, params: {loss: tukey}}"), "base.yaml");
  REQUIRE(bad.ok());
  auto refused = plugin_host::Estimator::open(bad->plugin, bad->params_json);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().message.find("params.loss") != std::string::npos);
}

TEST_CASE("gaussian beside joint on the Fig. 3.1 network and the shared-heading case") {
  auto gaussian = plugin_host::Estimator::open("gaussian");
  if (!gaussian) {
    WARN("gaussian plugin not available: " << gaussian.error().describe());
    return;
  }
  const Loaded g{std::make_shared<plugin_host::Estimator>(std::move(gaussian.value()))};
  const Network fig = accuracy::fig31_network();
  const auto gj = monte_carlo(fig, load("joint"), 400, 31);
  const auto gg = monte_carlo(fig, g, 400, 31);
  print("fig3.1 gaussian", gg);
  // The sequential scheme cannot beat the joint optimum (beyond Monte-Carlo noise).
  CHECK(gg.ratio_position > 0.97 * gj.ratio_position);
  const Network shared = accuracy::shared_heading_network(0.01, 3, 10);
  const auto sg = monte_carlo(shared, g, 400, 5);
  print("shared heading gaussian", sg);
}

TEST_CASE("joint at the bound on a 50-unit random network, 500 trials", "[.slow]") {
  const Network n = accuracy::random_network(50, 4);
  const auto r = monte_carlo(n, load("joint"), 500, 99);
  print("random50 joint", r);
  CHECK(r.failed_trials == 0);
  CHECK(r.ratio_position <= 1.05);
  CHECK(r.nees_per_dof >= r.nees_per_dof_low);
  CHECK(r.nees_per_dof <= r.nees_per_dof_high);
  CHECK(r.nees_per_dof_ci_low <= 1.0);
  CHECK(r.nees_per_dof_ci_high >= 1.0);
  CHECK(r.nodes_nees_in_band >= 42);  // 95 % of 47 is 44.7; binomial 1st percentile ≈ 41
  const auto robust = monte_carlo(n, load("joint", R"({"loss": "cauchy"})"), 500, 99, 0.05);
  print("random50 joint cauchy, 5 % outliers", robust);
  CHECK(robust.failed_trials <= 2);
  CHECK(robust.rmse_position_mm <= 1.2 * r.rmse_position_mm);
  auto gaussian = plugin_host::Estimator::open("gaussian");
  if (gaussian) {
    const Loaded g{std::make_shared<plugin_host::Estimator>(std::move(gaussian.value()))};
    print("random50 gaussian", monte_carlo(n, g, 500, 99));
  }
}

TEST_CASE("on the two-unit problem of Table 5.4 (trial 1, N = 1) joint agrees with gaussian") {
  auto gaussian = plugin_host::Estimator::open("gaussian");
  if (!gaussian) {
    WARN("gaussian plugin not available: " << gaussian.error().describe());
    return;
  }
  // Table 5.2 trial 1: Sensor 1 at [2571.6, 1079.4, -0.8113]; Table 5.5/5.6 N = 1 readings.
  estimation::Problem p;
  p.units.resize(2);
  p.units[0].id = "S1";
  p.units[0].pose = geometry::PoseGaussian{{2571.6, 1079.4, -0.8113}, Eigen::Matrix3d::Zero()};
  p.units[1].id = "S2";
  p.measurements = {{0, 1, 2558.4, -2.3623, 28.75, 0.002, 0.0},
                    {1, 0, 2563.0, -0.3651, 20.0, 0.0025, 0.0}};
  auto joint = plugin_host::Estimator::open("joint");
  REQUIRE(joint.ok());
  auto a = joint->solve(p);
  auto b = gaussian->solve(p);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  const auto& ja = a->units[1].pose;
  const auto& gb = b->units[1].pose;
  CHECK(ja.mean.x_mm == Approx(gb.mean.x_mm).margin(1e-6));
  CHECK(ja.mean.y_mm == Approx(gb.mean.y_mm).margin(1e-6));
  CHECK(ja.mean.phi_rad == Approx(gb.mean.phi_rad).margin(1e-9));
  // Table 5.4 prints [11.5, 1161.5, 0.3330] from inputs rounded to 0.1 mm / 1e-4 rad.
  CHECK(ja.mean.x_mm == Approx(11.5).margin(1.5));
  CHECK(ja.mean.y_mm == Approx(1161.5).margin(1.5));
  CHECK(ja.mean.phi_rad == Approx(0.3330).margin(2e-4));
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 2; ++c)
      CHECK(ja.cov(r, c) == Approx(gb.cov(r, c)).epsilon(1e-3).margin(1e-9));
  }
  CHECK(ja.cov(2, 2) == Approx(gb.cov(2, 2)).epsilon(1e-3));
}
