// The `joint` MAP estimator, driven through its C++ solver and, at the end, as a
// plugin loaded by name.
#include <dlfcn.h>
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <string>

#include "joint_solver.hpp"
#include "network.hpp"

using swarmloc::joint::Options;
using swarmloc::test::fig31_network;
using swarmloc::test::Instance;
using swarmloc::test::Network;
using swarmloc::test::wrap;

namespace {

Options options_from(const char* json) {
  Options o;
  std::string error;
  REQUIRE(swarmloc::joint::parse_options(json, o, error));
  return o;
}

void solve_ok(Instance& in, const Options& o, swarmloc::joint::Report* report = nullptr) {
  std::string error;
  const bool ok = swarmloc::joint::solve(in.problem, o, in.solution, error, report);
  INFO(error);
  REQUIRE(ok);
}

Eigen::Matrix3d cov_of(const swl_unit_estimate& e) {
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(e.cov);
}

// Fisher information of all measurements over the unknown unit poses, by central finite
// differences of the measurement model: an independent check of the plugin's Jacobians and of
// its selected inverse.
Eigen::MatrixXd dense_fisher(const Network& net) {
  std::vector<int> var(net.unit_count, -1);
  int n = 0;
  for (unsigned i = 0; i < net.unit_count; ++i) {
    if (net.known[i] == 0) {
      var[i] = n;
      n += 3;
    }
  }
  Eigen::MatrixXd f = Eigen::MatrixXd::Zero(n, n);
  auto predict = [&](const Network& w, const swarmloc::test::Edge& e) {
    const auto& a = w.truth[e.from];
    const auto& b = w.truth[e.to];
    return Eigen::Vector2d(std::hypot(b.x - a.x, b.y - a.y),
                           std::atan2(b.y - a.y, b.x - a.x) - a.phi);
  };
  for (const auto& e : net.edges) {
    Eigen::MatrixXd j = Eigen::MatrixXd::Zero(2, n);
    for (unsigned node : {e.from, e.to}) {
      if (var[node] < 0) continue;
      for (int k = 0; k < 3; ++k) {
        Network plus = net;
        Network minus = net;
        const double h = k == 2 ? 1e-6 : 1e-3;
        double* pp = k == 0   ? &plus.truth[node].x
                     : k == 1 ? &plus.truth[node].y
                              : &plus.truth[node].phi;
        double* pm = k == 0   ? &minus.truth[node].x
                     : k == 1 ? &minus.truth[node].y
                              : &minus.truth[node].phi;
        *pp += h;
        *pm -= h;
        Eigen::Vector2d d = predict(plus, e) - predict(minus, e);
        d(1) = wrap(d(1));
        j.col(var[node] + k) = d / (2.0 * h);
      }
    }
    const Eigen::Matrix2d r_inv = Eigen::Vector2d(1.0 / (net.sigma_rho * net.sigma_rho),
                                                  1.0 / (net.sigma_theta * net.sigma_theta))
                                      .asDiagonal();
    f += j.transpose() * r_inv * j;
  }
  return f;
}

}  // namespace

TEST_CASE("noise-free measurements recover every pose of the Fig. 3.1 network exactly") {
  const Network net = fig31_network();
  Instance in(net, net.measure(nullptr));
  swarmloc::joint::Report report;
  solve_ok(in, Options{}, &report);
  for (unsigned i = 0; i < net.unit_count; ++i) {
    const swl_unit_estimate& e = in.unit_estimates[i];
    CHECK(e.resolution == SWL_FULL_POSE);
    CHECK(e.pose[0] == Approx(net.truth[i].x).margin(1e-6));
    CHECK(e.pose[1] == Approx(net.truth[i].y).margin(1e-6));
    CHECK(wrap(e.pose[2] - net.truth[i].phi) == Approx(0.0).margin(1e-9));
  }
  CHECK(report.final_cost < 1e-12);
  CHECK(report.state_size == 9);
  CHECK(report.measurements_used == 12);
}

TEST_CASE("marginal covariances equal the inverse Fisher information at the truth") {
  const Network net = fig31_network();
  Instance in(net, net.measure(nullptr));
  solve_ok(in, Options{});
  const Eigen::MatrixXd crlb = dense_fisher(net).inverse();
  int v = 0;
  for (unsigned i = 0; i < net.unit_count; ++i) {
    if (net.known[i] != 0) {
      CHECK(cov_of(in.unit_estimates[i]).isZero(0.0));  // exact anchors pass through
      continue;
    }
    const Eigen::Matrix3d expected = crlb.block<3, 3>(v, v);
    const Eigen::Matrix3d got = cov_of(in.unit_estimates[i]);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        INFO("unit " << net.ids[i] << " cov(" << r << "," << c << ")");
        CHECK(got(r, c) == Approx(expected(r, c)).epsilon(1e-4).margin(1e-12));
      }
    }
    v += 3;
  }
}

TEST_CASE(
    "two-unit inter-calibration agrees with thesis eq. 4.47-4.52 (Table 5.4, trial 1, N = 1)") {
  // Table 5.2 trial 1: Sensor 1 at [2571.6, 1079.4, -0.8113]; Table 5.5/5.6 N = 1 readings.
  // σ chosen so that eq. 4.47 merges the two ranges to Table 5.5's 2561.5 mm.
  Network net;
  net.add_unit("S1", {2571.6, 1079.4, -0.8113}, true);
  net.add_unit("S2", {0, 0, 0}, false);
  Instance in(net, {});
  const double s12 = 28.75;
  const double s21 = 20.0;
  const double st12 = 0.002;
  const double st21 = 0.0025;
  in.measurements = {{0, 1, 2558.4, -2.3623, s12, st12, 0.0},
                     {1, 0, 2563.0, -0.3651, s21, st21, 0.0}};
  in.finish();
  solve_ok(in, Options{});
  const swl_unit_estimate& e = in.unit_estimates[1];
  REQUIRE(e.resolution == SWL_FULL_POSE);

  // eq. 4.47: inverse-variance merged range; eq. 4.48: position; eq. 4.52: orientation.
  const double rho = (s21 * s21 * 2558.4 + s12 * s12 * 2563.0) / (s12 * s12 + s21 * s21);
  const double var_rho = s12 * s12 * s21 * s21 / (s12 * s12 + s21 * s21);
  const double beta = -0.8113 + -2.3623;
  const Eigen::Vector2d s2(2571.6 + rho * std::cos(beta), 1079.4 + rho * std::sin(beta));
  const double phi2 = wrap(swarmloc::test::kPi - 0.8113 - 2.3623 + 0.3651);
  CHECK(rho == Approx(2561.5).margin(0.05));
  CHECK(e.pose[0] == Approx(s2.x()).margin(1e-6));
  CHECK(e.pose[1] == Approx(s2.y()).margin(1e-6));
  CHECK(e.pose[2] == Approx(phi2).margin(1e-9));
  // Table 5.4 prints [11.5, 1161.5, 0.3330]; its inputs are rounded to 0.1 mm / 1e-4 rad.
  CHECK(e.pose[0] == Approx(11.5).margin(1.5));
  CHECK(e.pose[1] == Approx(1161.5).margin(1.5));
  CHECK(e.pose[2] == Approx(0.3330).margin(2e-4));

  Eigen::Matrix2d jg;
  jg << std::cos(beta), -rho * std::sin(beta), std::sin(beta), rho * std::cos(beta);
  const Eigen::Matrix2d expected_pos =
      jg * Eigen::Vector2d(var_rho, st12 * st12).asDiagonal() * jg.transpose();
  const Eigen::Matrix3d cov = cov_of(e);
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 2; ++c) CHECK(cov(r, c) == Approx(expected_pos(r, c)).epsilon(1e-6));
  }
  CHECK(cov(2, 2) == Approx(st12 * st12 + st21 * st21).epsilon(1e-6));
}

TEST_CASE("headings and bearings across +-pi are handled on the circle") {
  Network net;
  net.add_unit("A", {0.0, 0.0, 3.1405}, true);         // just below +π
  net.add_unit("B", {-3000.0, 10.0, -3.1405}, false);  // just above -π
  net.add_unit("C", {-3000.0, -2500.0, 3.1411}, false);
  net.mutual(0, 1);
  net.mutual(0, 2);
  net.mutual(1, 2);
  std::mt19937_64 rng(7);
  Instance in(net, net.measure(&rng, 5));
  solve_ok(in, Options{});
  for (unsigned i = 1; i < 3; ++i) {
    const swl_unit_estimate& e = in.unit_estimates[i];
    CHECK(e.pose[2] >= -swarmloc::test::kPi);
    CHECK(e.pose[2] < swarmloc::test::kPi);
    CHECK(std::abs(wrap(e.pose[2] - net.truth[i].phi)) < 0.01);
    CHECK(std::hypot(e.pose[0] - net.truth[i].x, e.pose[1] - net.truth[i].y) < 60.0);
  }
}

TEST_CASE("with no unit known the solution is in the frame of the named gauge unit") {
  Network net = fig31_network();
  for (int& k : net.known) k = 0;
  Instance in(net, net.measure(nullptr));
  swarmloc::joint::Report report;
  solve_ok(in, options_from(R"({"gauge": "S3"})"), &report);
  CHECK(report.used_gauge);
  const auto& g = net.truth[2];
  const swl_unit_estimate& s3 = in.unit_estimates[2];
  CHECK(s3.pose[0] == 0.0);
  CHECK(s3.pose[1] == 0.0);
  CHECK(s3.pose[2] == 0.0);
  CHECK(cov_of(s3).isZero(0.0));
  for (unsigned i = 0; i < net.unit_count; ++i) {
    // Truth expressed in S3's frame.
    const double dx = net.truth[i].x - g.x;
    const double dy = net.truth[i].y - g.y;
    const double x = std::cos(g.phi) * dx + std::sin(g.phi) * dy;
    const double y = -std::sin(g.phi) * dx + std::cos(g.phi) * dy;
    const swl_unit_estimate& e = in.unit_estimates[i];
    REQUIRE(e.resolution == SWL_FULL_POSE);
    CHECK(e.pose[0] == Approx(x).margin(1e-6));
    CHECK(e.pose[1] == Approx(y).margin(1e-6));
    CHECK(wrap(e.pose[2] - (net.truth[i].phi - g.phi)) == Approx(0.0).margin(1e-9));
    if (i != 2) CHECK(cov_of(e).determinant() > 0.0);
  }
  std::string error;
  Options bad = options_from(R"({"gauge": "S9"})");
  CHECK_FALSE(swarmloc::joint::solve(in.problem, bad, in.solution, error));
  CHECK(error.find("S9") != std::string::npos);
}

TEST_CASE("units seen but blind get position only, unconnected nodes stay unresolved") {
  Network net;
  net.add_unit("K", {0, 0, 0}, true);
  net.add_unit("Blind", {2000, 500, 1.0}, false);   // measured, measures nothing
  net.add_unit("Far", {9000, 9000, 0.0}, false);    // nothing at all
  net.add_unit("Res", {-1500, 2000, -0.7}, false);  // only measures K and L1: resection
  net.add_landmark("L1", 1000, -1200);
  net.add_landmark("L2", 50000, 0);
  net.edges = {{0, 1}, {0, 4}, {3, 0}, {3, 4}};
  Instance in(net, net.measure(nullptr));
  solve_ok(in, Options{});
  CHECK(in.unit_estimates[1].resolution == SWL_POSITION_ONLY);
  CHECK(in.unit_estimates[1].pose[0] == Approx(2000).margin(1e-6));
  CHECK(in.unit_estimates[1].cov[8] == 0.0);
  CHECK(in.unit_estimates[1].cov[0] > 0.0);
  CHECK(in.unit_estimates[2].resolution == SWL_UNRESOLVED);
  CHECK(in.unit_estimates[3].resolution == SWL_FULL_POSE);
  CHECK(in.unit_estimates[3].pose[0] == Approx(-1500).margin(1e-6));
  CHECK(in.unit_estimates[3].pose[2] == Approx(-0.7).margin(1e-9));
  CHECK(in.landmark_estimates[0].resolution == SWL_POSITION_ONLY);
  CHECK(in.landmark_estimates[0].position[1] == Approx(-1200).margin(1e-6));
  CHECK(in.landmark_estimates[0].cov[0] > 0.0);
  CHECK(in.landmark_estimates[1].resolution == SWL_UNRESOLVED);
}

TEST_CASE("a known unit with a covariance is a prior that the measurements refine") {
  Network net = fig31_network();
  std::mt19937_64 rng(3);
  Instance in(net, net.measure(&rng, 20));
  const double var_xy = 100.0 * 100.0;
  const double var_phi = 0.05 * 0.05;
  in.units[3].cov[0] = in.units[3].cov[4] = var_xy;
  in.units[3].cov[8] = var_phi;
  in.units[3].pose[0] += 80.0;  // prior mean off by 0.8 σ
  solve_ok(in, Options{});
  const swl_unit_estimate& s4 = in.unit_estimates[3];
  const Eigen::Matrix3d cov = cov_of(s4);
  CHECK(cov(0, 0) < var_xy);
  CHECK(cov(2, 2) < var_phi);
  // Measurements pull it back toward the truth (S1 is exact).
  CHECK(std::abs(s4.pose[0] - net.truth[3].x) < 40.0);
}

TEST_CASE("robust loss rejects a missed-landmark range and a 1 cm weak return") {
  Network net = fig31_network();
  std::mt19937_64 rng(11);
  std::vector<swl_measurement> m = net.measure(&rng, 4);
  Instance clean(net, m);
  solve_ok(clean, Options{});
  // Thesis §5.1.2 outliers: the beam passes a missed landmark (range too long by metres) and a
  // weak return reads 1 cm (range 10 mm + R).
  m[1].rho += 2500.0;
  m[6].rho = 63.0;
  Instance plain(net, m);
  solve_ok(plain, Options{});
  Instance robust(net, m);
  swarmloc::joint::Report report;
  solve_ok(robust, options_from(R"({"loss": "cauchy", "loss_scale": 3})"), &report);
  CHECK(report.measurements_downweighted >= 2);
  double plain_err = 0.0;
  double robust_err = 0.0;
  for (unsigned i : {1u, 2u, 4u}) {
    auto d = [&](const Instance& x) {
      return std::hypot(x.unit_estimates[i].pose[0] - clean.unit_estimates[i].pose[0],
                        x.unit_estimates[i].pose[1] - clean.unit_estimates[i].pose[1]);
    };
    plain_err = std::max(plain_err, d(plain));
    robust_err = std::max(robust_err, d(robust));
  }
  CHECK(plain_err > 30.0);  // least squares is dragged off by tens of mm
  CHECK(robust_err < 5.0);
  Instance huber(net, m);
  solve_ok(huber, options_from(R"({"loss": "huber"})"));
  double huber_err = 0.0;
  for (unsigned i : {1u, 2u, 4u}) {
    huber_err = std::max(
        huber_err, std::hypot(huber.unit_estimates[i].pose[0] - clean.unit_estimates[i].pose[0],
                              huber.unit_estimates[i].pose[1] - clean.unit_estimates[i].pose[1]));
  }
  CHECK(huber_err < plain_err / 4.0);
}

TEST_CASE("NEES of the joint estimate is consistent over fresh noise") {
  const Network net = fig31_network();
  std::mt19937_64 rng(2024);
  const int trials = 300;
  double nees_sum = 0.0;
  int count = 0;
  for (int t = 0; t < trials; ++t) {
    Instance in(net, net.measure(&rng));
    solve_ok(in, Options{});
    for (unsigned i : {1u, 2u, 4u}) {
      const swl_unit_estimate& e = in.unit_estimates[i];
      const Eigen::Vector3d err(e.pose[0] - net.truth[i].x, e.pose[1] - net.truth[i].y,
                                wrap(e.pose[2] - net.truth[i].phi));
      nees_sum += err.dot(cov_of(e).ldlt().solve(err));
      ++count;
    }
  }
  // 900 samples of χ²(3) (correlated across the three units of a trial): the mean is 3 with a
  // standard error of about 0.1 to 0.14.
  const double mean = nees_sum / count;
  CHECK(mean > 2.6);
  CHECK(mean < 3.4);
}

TEST_CASE("bad input is refused with the offending field named") {
  const Network net = fig31_network();
  std::string error;
  {
    Instance in(net, net.measure(nullptr));
    in.measurements[3].sigma_theta = 0.0;
    CHECK_FALSE(swarmloc::joint::solve(in.problem, Options{}, in.solution, error));
    CHECK(error.find("measurement 3") != std::string::npos);
    CHECK(error.find("sigma_theta") != std::string::npos);
  }
  {
    Instance in(net, net.measure(nullptr));
    in.measurements[0].to = 99;
    CHECK_FALSE(swarmloc::joint::solve(in.problem, Options{}, in.solution, error));
    CHECK(error.find("measurement 0: to") != std::string::npos);
  }
  {
    Instance in(net, net.measure(nullptr));
    in.measurements[2].rho = std::nan("");
    CHECK_FALSE(swarmloc::joint::solve(in.problem, Options{}, in.solution, error));
    CHECK(error.find("rho") != std::string::npos);
  }
  {
    Instance in(net, net.measure(nullptr));
    in.units[0].cov[1] = 5.0;  // not symmetric
    CHECK_FALSE(swarmloc::joint::solve(in.problem, Options{}, in.solution, error));
    CHECK(error.find("S1") != std::string::npos);
  }
  Options o;
  CHECK_FALSE(swarmloc::joint::parse_options(R"({"loss": "tukey"})", o, error));
  CHECK(error.find("params.loss") != std::string::npos);
  CHECK_FALSE(swarmloc::joint::parse_options(R"({"los_scale": 2})", o, error));
  CHECK(error.find("params.los_scale") != std::string::npos);
  CHECK_FALSE(swarmloc::joint::parse_options(R"({"loss_scale": -1})", o, error));
  CHECK_FALSE(swarmloc::joint::parse_options("[1,2]", o, error));
}

TEST_CASE("the plugin loads by file name and answers through the C ABI") {
  const std::string path =
      std::string(SWARMLOC_BINARY_DIR) + "/plugins/libswarmloc_estimator_joint.so";
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  INFO(path << ": " << (handle == nullptr ? dlerror() : ""));
  REQUIRE(handle != nullptr);
  auto entry =
      reinterpret_cast<swl_estimator_entry_fn>(dlsym(handle, SWARMLOC_ESTIMATOR_ENTRY_POINT));
  REQUIRE(entry != nullptr);
  const swl_estimator_api* api = entry();
  CHECK(api->abi_version == SWARMLOC_ESTIMATOR_ABI_VERSION);
  CHECK(api->struct_size == sizeof(swl_estimator_api));
  CHECK(std::string(api->name) == "joint");
  // Only the entry point is exported.
  CHECK(dlsym(handle,
              "_ZN8swarmloc5joint5solveERK11swl_problemRKNS0_7OptionsER12swl_solutionRNSt7__"
              "cxx1112basic_stringIcSt11char_traitsIcESaIcEEEPNS0_6ReportE") == nullptr);

  CHECK(api->create(R"({"loss": "nope"})") == nullptr);
  CHECK(std::string(api->last_error(nullptr)).find("params.loss") != std::string::npos);

  swl_estimator* est = api->create(R"({"loss": "huber"})");
  REQUIRE(est != nullptr);
  const Network net = fig31_network();
  Instance in(net, net.measure(nullptr));
  CHECK(api->solve(est, &in.problem, &in.solution) == 0);
  CHECK(std::string(api->last_error(est)).empty());
  CHECK(in.unit_estimates[4].pose[0] == Approx(6000.0).margin(1e-6));
  in.measurements[0].sigma_rho = -1;
  CHECK(api->solve(est, &in.problem, &in.solution) != 0);
  CHECK(std::string(api->last_error(est)).find("sigma_rho") != std::string::npos);
  api->destroy(est);
  dlclose(handle);
}
