// The `smoother` estimator: a fixed-lag smoother over the moving swarm's states, fed the
// base's overlapping windows of timestamped range-bearing readings.
#include <dlfcn.h>
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <numbers>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "selected_inverse.hpp"
#include "smoother.hpp"

using swarmloc::smoother::Options;
using swarmloc::smoother::Smoother;

namespace {

constexpr double kPi = std::numbers::pi;
double wrap(double a) {
  return a - 2.0 * kPi * std::floor((a + kPi) / (2.0 * kPi));
}

struct Pose {
  double x, y, phi;
};
using Path = std::function<Pose(double)>;

// Three known units around a field; one unknown unit U drives a path. Readings come at 5 Hz
// both ways while U is `visible`; the base hands over the last `window` seconds each second.
struct Scene {
  std::vector<std::string> ids = {"S1", "S2", "S3", "U"};
  std::vector<swl_unit> units;
  std::vector<swl_measurement> all;
  std::vector<swl_measurement> window;
  std::vector<swl_unit_estimate> out;
  swl_problem problem{};
  swl_solution solution{};
  Path path;
  std::mt19937_64 rng{7};
  double sigma_rho = 25.0;
  double sigma_theta = 0.002;

  explicit Scene(Path p) : path(std::move(p)) {
    units = {{ids[0].c_str(), 1, {0.0, 0.0, 0.5}, {}},
             {ids[1].c_str(), 1, {6000.0, 0.0, 2.0}, {}},
             {ids[2].c_str(), 1, {3000.0, 6000.0, -1.5}, {}},
             {ids[3].c_str(), 0, {}, {}}};
    out.resize(4);
  }
  Pose known(unsigned i) const { return {units[i].pose[0], units[i].pose[1], units[i].pose[2]}; }
  swl_measurement reading(unsigned from, unsigned to, const Pose& a, const Pose& b, double t) {
    std::normal_distribution<double> n01(0.0, 1.0);
    swl_measurement m{};
    m.from = from;
    m.to = to;
    m.rho = std::hypot(b.x - a.x, b.y - a.y) + sigma_rho * n01(rng);
    m.theta = wrap(std::atan2(b.y - a.y, b.x - a.x) - a.phi + sigma_theta * n01(rng));
    m.sigma_rho = sigma_rho;
    m.sigma_theta = sigma_theta;
    m.t = t;
    return m;
  }
  // Readings over [t0, t1): each known unit reads U, U reads each known unit 50 ms later.
  void record(double t0, double t1) {
    for (double t = t0; t < t1 - 1e-9; t += 0.2) {
      for (unsigned k : {0u, 1u, 2u}) {
        all.push_back(reading(k, 3, known(k), path(t), t));
        all.push_back(reading(3, k, path(t + 0.05), known(k), t + 0.05));
      }
    }
  }
  // The base's problem at time t: the readings of the last `span` seconds.
  swl_problem& view(double t, double span = 10.0) {
    window.clear();
    for (const auto& m : all)
      if (m.t <= t && m.t > t - span) window.push_back(m);
    problem = {4, units.data(), 0, nullptr, static_cast<uint32_t>(window.size()), window.data(), t};
    solution = {out.data(), nullptr};
    return problem;
  }
  double position_error(double t) const {
    const Pose p = path(t);
    return std::hypot(out[3].pose[0] - p.x, out[3].pose[1] - p.y);
  }
  double heading_error(double t) const { return std::abs(wrap(out[3].pose[2] - path(t).phi)); }
};

void solve_ok(Smoother& s, Scene& scene, double t) {
  std::string error;
  const bool ok = s.solve(scene.view(t), scene.solution, error);
  INFO(error);
  REQUIRE(ok);
}

// Drives east at 100 mm/s, then (from t = 6 s) turns on the spot at 0.6 rad/s for 2.6 s, then
// drives on in its new direction.
Pose turning_path(double t) {
  const double v = 100.0, turn_start = 6.0, turn = 0.6 * 2.6;
  if (t < turn_start) return {1500.0 + v * t, 2000.0, 0.0};
  if (t < turn_start + 2.6) return {1500.0 + v * turn_start, 2000.0, 0.6 * (t - turn_start)};
  const double d = v * (t - turn_start - 2.6);
  return {1500.0 + v * turn_start + d * std::cos(turn), 2000.0 + d * std::sin(turn), turn};
}

}  // namespace

TEST_CASE("the smoother plugin loads by file name, names bad params and keeps state") {
  const std::string path =
      std::string(SWARMLOC_BINARY_DIR) + "/plugins/libswarmloc_estimator_smoother.so";
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  INFO(path);
  REQUIRE(handle != nullptr);
  auto entry =
      reinterpret_cast<swl_estimator_entry_fn>(dlsym(handle, SWARMLOC_ESTIMATOR_ENTRY_POINT));
  REQUIRE(entry != nullptr);
  const swl_estimator_api* api = entry();
  CHECK(api->abi_version == SWARMLOC_ESTIMATOR_ABI_VERSION);
  CHECK(std::string(api->name) == "smoother");
  CHECK(api->create(R"({"window_s": "long"})") == nullptr);
  CHECK(std::string(api->last_error(nullptr)).find("params.window_s") != std::string::npos);
  CHECK(api->create(R"({"no_such_key": 1})") == nullptr);
  CHECK(std::string(api->last_error(nullptr)).find("params.no_such_key") != std::string::npos);
  swl_estimator* est = api->create("{}");
  REQUIRE(est != nullptr);
  CHECK(std::string(api->last_error(est)).empty());
  Scene s(turning_path);
  s.record(0.0, 4.0);
  for (double t = 1.0; t <= 4.0; t += 1.0) CHECK(api->solve(est, &s.view(t), &s.solution) == 0);
  CHECK(s.out[3].resolution == SWL_FULL_POSE);
  CHECK(s.position_error(4.0) < 60.0);
  CHECK(s.out[0].resolution == SWL_FULL_POSE);  // a known unit: its given pose
  CHECK(s.out[0].pose[0] == 0.0);
  s.window.clear();
  swl_measurement bad{};
  bad.from = 9;
  s.window.push_back(bad);
  s.problem.measurement_count = 1;
  s.problem.measurements = s.window.data();
  CHECK(api->solve(est, &s.problem, &s.solution) != 0);
  CHECK(std::string(api->last_error(est)).find("measurement 0") != std::string::npos);
  CHECK(api->solve(est, nullptr, &s.solution) != 0);
  // The optional smoothed(): in the table, through the same barrier.
  REQUIRE(api->struct_size >= sizeof(swl_estimator_api));
  REQUIRE(api->smoothed != nullptr);
  CHECK(api->smoothed(est, 3.0, &s.view(4.0), &s.solution) == 0);
  CHECK(s.out[3].resolution == SWL_FULL_POSE);
  CHECK(std::hypot(s.out[3].pose[0] - turning_path(3.0).x, s.out[3].pose[1] - 2000.0) < 60.0);
  CHECK(api->smoothed(est, 3.0, nullptr, &s.solution) != 0);
  CHECK(std::string(api->last_error(est)).find("smoothed: NULL") != std::string::npos);
  api->destroy(est);
  dlclose(handle);
}

TEST_CASE("smoother params: defaults, every key checked, unknown keys named") {
  Options o;
  std::string error;
  CHECK(swarmloc::smoother::parse_options(nullptr, o, error));
  CHECK(o.window_s == 5.0);
  CHECK(swarmloc::smoother::parse_options(
      R"({"window_s": 3, "loss": "cauchy", "forward_only": false, "max_iterations": 4})", o,
      error));
  CHECK(o.window_s == 3.0);
  CHECK(o.loss == swarmloc::smoother::Loss::kCauchy);
  CHECK_FALSE(o.forward_only);
  CHECK(o.max_iterations == 4);
  CHECK_FALSE(swarmloc::smoother::parse_options(R"({"loss": "tukey"})", o, error));
  CHECK(error.find("params.loss") != std::string::npos);
  CHECK_FALSE(swarmloc::smoother::parse_options(R"({"gate": -1})", o, error));
  CHECK(error.find("params.gate") != std::string::npos);
  CHECK_FALSE(swarmloc::smoother::parse_options(R"({"windows": 1})", o, error));
  CHECK(error.find("params.windows") != std::string::npos);
  CHECK_FALSE(swarmloc::smoother::parse_options("[1]", o, error));
  CHECK(
      swarmloc::smoother::parse_options(R"({"reinit_after": 0, "reinit_span_s": 1.5})", o, error));
  CHECK(o.reinit_after == 0);
  CHECK(o.reinit_span_s == 1.5);
  CHECK_FALSE(swarmloc::smoother::parse_options(R"({"reinit_after": -1})", o, error));
  CHECK(error.find("params.reinit_after") != std::string::npos);
}

TEST_CASE("overlapping windows take each reading in once") {
  Scene s(turning_path);
  s.record(0.0, 5.0);
  Smoother sm{Options{}};
  for (double t = 1.0; t <= 5.0; t += 1.0) solve_ok(sm, s, t);
  const auto& st = sm.stats();
  CHECK(st.measurements == s.all.size() - 0);  // every reading once...
  CHECK(st.duplicates > 0);                    // ...though most came several times
  CHECK(s.position_error(5.0) < 50.0);
  CHECK(s.heading_error(5.0) < 0.02);
}

TEST_CASE("a unit through a turn nobody saw is recovered once readings resume") {
  Scene s(turning_path);
  s.record(0.0, 5.5);    // driving east, seen
  s.record(10.0, 20.0);  // turned unseen (6.0 to 8.6 s), driving on; seen again from 10 s
  Smoother sm{Options{}};
  for (double t = 1.0; t <= 9.0; t += 1.0) solve_ok(sm, s, t);
  // Unseen: the estimate coasts east, its heading wrong by the whole turn.
  CHECK(s.heading_error(9.0) > 1.0);
  solve_ok(sm, s, 11.0);
  solve_ok(sm, s, 12.0);
  INFO("heading error " << s.heading_error(12.0) << " position error " << s.position_error(12.0));
  CHECK(s.heading_error(12.0) < 0.02);
  CHECK(s.position_error(12.0) < 60.0);
  for (double t = 13.0; t <= 20.0; t += 1.0) solve_ok(sm, s, t);
  CHECK(s.heading_error(20.0) < 0.02);
  CHECK(s.position_error(20.0) < 60.0);
}

TEST_CASE("a heading wrong by pi is recovered when the unit's readings arrive") {
  // U is placed by the anchors' readings of it alone, its own readings arriving only later:
  // until then its heading is whatever the start made it. Force it π off: the first of its
  // own readings are rotated by π (a mis-seeded start), the later ones are true.
  Scene s([](double t) { return Pose{2000.0 + 100.0 * t, 2500.0, 0.3}; });
  s.record(0.0, 12.0);
  for (auto& m : s.all)
    if (m.from == 3 && m.t < 1.0) m.theta = wrap(m.theta + kPi);
  // The rotated readings alone: the smoother takes U's heading π off.
  std::vector<swl_measurement> later;
  for (auto& m : s.all)
    if (m.from == 3 && m.t >= 1.0 && m.t < 6.0) later.push_back(m);
  std::erase_if(s.all,
                [](const swl_measurement& m) { return m.from == 3 && m.t >= 1.0 && m.t < 6.0; });
  Smoother sm{Options{}};
  for (double t = 1.0; t <= 5.0; t += 1.0) solve_ok(sm, s, t);
  CHECK(s.heading_error(5.0) > 2.5);
  for (double t = 6.0; t <= 10.0; t += 1.0) solve_ok(sm, s, t);
  INFO("heading error " << s.heading_error(10.0));
  CHECK(s.heading_error(10.0) < 0.02);
  CHECK(s.position_error(10.0) < 60.0);
  CHECK(sm.stats().headings_reseeded >= 1);
}

TEST_CASE("a reading of the wrong unit is rejected by the gate and counted") {
  Scene s([](double t) { return Pose{2000.0 + 100.0 * t, 2500.0, 0.3}; });
  s.record(0.0, 14.0);
  // S2 mistakes another unit, 2 m from U, for U: a whole visit of 10 readings.
  const Pose other{4500.0, 1500.0, 0.0};
  for (double t = 5.0; t < 7.0; t += 0.2)
    s.all.push_back(s.reading(1, 3, s.known(1), other, t + 0.01));
  SECTION("gated") {
    Smoother sm{Options{}};
    for (double t = 1.0; t <= 14.0; t += 1.0) {
      solve_ok(sm, s, t);
      CHECK(s.position_error(t) < 60.0);
    }
    CHECK(sm.stats().rejected == 10);
    CHECK(sm.stats().rejected_now == 0);  // by t = 14 they have left the window
    CHECK(sm.stats().outliers_marginalized == 10);
  }
  SECTION("without the gate and the robust loss they pull the estimate off") {
    Options o;
    o.gate = 1e12;
    o.loss = swarmloc::smoother::Loss::kNone;
    // A motion model as tight as the scene's straight drive: the pull shows in full.
    o.along_noise = 400.0;
    o.lateral_noise = 25.0;
    Smoother sm{o};
    double worst = 0.0;
    for (double t = 1.0; t <= 10.0; t += 1.0) {
      solve_ok(sm, s, t);
      worst = std::max(worst, s.position_error(t));
    }
    CHECK(sm.stats().rejected == 0);
    CHECK(worst > 100.0);
  }
}

TEST_CASE("a unit placed on an outlier is placed again from its newest readings") {
  // U's first readings are S1 mistaking another unit 2.5 m away for it, a visit of 3 s: U is
  // placed there, and the outliers are all its window knows. The correct readings after them
  // fail the gate against that placement: U is removed and placed again from them, counted.
  Scene s([](double t) { return Pose{2000.0 + 100.0 * t, 2500.0, 0.3}; });
  s.record(3.0, 16.0);
  const Pose other{4000.0, 1000.0, 0.0};
  std::vector<swl_measurement> first;
  for (double t = 0.0; t < 2.9; t += 0.2) first.push_back(s.reading(0, 3, s.known(0), other, t));
  s.all.insert(s.all.begin(), first.begin(), first.end());
  SECTION("re-placed") {
    Smoother sm{Options{}};
    solve_ok(sm, s, 2.9);
    INFO("error at the outlier's placement " << s.position_error(2.9));
    CHECK(s.position_error(2.9) > 2000.0);
    for (double t = 4.0; t <= 16.0; t += 1.0) solve_ok(sm, s, t);
    INFO("error " << s.position_error(16.0) << " replaced " << sm.stats().replaced);
    CHECK(sm.stats().replaced >= 1);
    CHECK(s.position_error(16.0) < 60.0);
    CHECK(s.heading_error(16.0) < 0.02);
  }
  SECTION("reinit_after 0 never re-places") {
    Options o;
    o.reinit_after = 0;
    Smoother sm{o};
    solve_ok(sm, s, 2.9);
    for (double t = 4.0; t <= 16.0; t += 1.0) solve_ok(sm, s, t);
    CHECK(sm.stats().replaced == 0);
  }
}

TEST_CASE("marginalization keeps the estimate consistent over a long run (NEES in the chi2 band)") {
  // A unit driving a slow arc, 120 s. A 3 s window marginalizes one state every
  // state_interval_s over the run; what they knew lives on in the prior, so the estimate matches a
  // window that never slides (the whole run, 1000 s) and its claimed covariance matches its errors.
  Scene s([](double t) {
    const double w = 0.05;
    return Pose{3000.0 + 2000.0 * std::sin(w * t), 2500.0 - 2000.0 * std::cos(w * t) + 2000.0,
                wrap(w * t)};
  });
  s.sigma_theta = 0.004;
  s.record(0.0, 120.0);
  Options o;
  o.speed_noise = 100.0;  // the model's noise as the truth's motion: steady speed, slow turn
  o.heading_noise = 1e-3;
  o.window_s = 3.0;
  Smoother sliding{o};
  o.window_s = 1000.0;
  Smoother batch{o};
  double nees = 0.0;
  double worst_gap = 0.0, worst_cov_ratio = 0.0;
  int n = 0;
  for (double t = 1.0; t <= 120.0; t += 1.0) {
    solve_ok(batch, s, t);
    const auto whole = s.out[3];
    solve_ok(sliding, s, t);
    if (t < 10.0) continue;
    const auto& e = s.out[3];
    worst_gap =
        std::max(worst_gap, std::hypot(e.pose[0] - whole.pose[0], e.pose[1] - whole.pose[1]));
    worst_cov_ratio = std::max(worst_cov_ratio, std::abs(e.cov[0] / whole.cov[0] - 1.0));
    const Pose p = s.path(t);
    const Eigen::Vector2d d(e.pose[0] - p.x, e.pose[1] - p.y);
    Eigen::Matrix2d c;
    c << e.cov[0], e.cov[1], e.cov[3], e.cov[4];
    nees += d.dot(c.ldlt().solve(d));
    ++n;
  }
  nees /= n;
  INFO("mean position NEES " << nees << " over " << n << " solves (ideal 2); sliding vs whole-run "
                             << worst_gap << " mm, covariance " << worst_cov_ratio);
  CHECK(sliding.stats().marginalized_states > 0.9 * (120.0 - 3.0) / o.state_interval_s);
  CHECK(sliding.stats().prior_variables > 0);
  CHECK(batch.stats().marginalized_states == 0);
  CHECK(worst_gap < 1.0);
  CHECK(worst_cov_ratio < 0.01);
  // χ²(2·111)/111 at 0.1 % / 99.9 % is [1.53, 2.55] for independent samples; successive solves
  // share most of their readings and the motion model's noise floors make it conservative, so
  // the band is wider below.
  CHECK(nees > 0.5);
  CHECK(nees < 3.5);
}

TEST_CASE("the smoothed estimate of a past instant uses the readings after it") {
  // U turns on the spot from 6.0 to 8.6 s, seen throughout. At 7 s the causal estimate has
  // only the turn's start; asked again at 10 s for 7 s, the smoother has both sides of it.
  Scene s(turning_path);
  s.sigma_theta = 0.01;
  s.record(0.0, 12.0);
  Smoother sm{Options{}};
  std::string error;
  for (double t = 1.0; t <= 7.0; t += 1.0) solve_ok(sm, s, t);
  const Pose truth = turning_path(7.0);
  const double causal = std::hypot(s.out[3].pose[0] - truth.x, s.out[3].pose[1] - truth.y) +
                        1000.0 * std::abs(wrap(s.out[3].pose[2] - truth.phi));
  for (double t = 8.0; t <= 10.0; t += 1.0) solve_ok(sm, s, t);
  std::vector<swl_unit_estimate> past(4);
  swl_solution out{past.data(), nullptr};
  REQUIRE(sm.smoothed(s.view(10.0), 7.0, out, error));
  REQUIRE(past[3].resolution == SWL_FULL_POSE);
  CHECK(past[0].resolution == SWL_FULL_POSE);  // a known unit, echoed
  const double smoothed = std::hypot(past[3].pose[0] - truth.x, past[3].pose[1] - truth.y) +
                          1000.0 * std::abs(wrap(past[3].pose[2] - truth.phi));
  INFO("causal " << causal << ", smoothed " << smoothed << " (mm + 1000 × rad)");
  CHECK(smoothed < 40.0);
  CHECK(smoothed < causal);
  // 7 s is still in the 5 s window at 10 s; 2 s has been marginalized: nothing held there.
  REQUIRE(sm.smoothed(s.view(10.0), 2.0, out, error));
  CHECK(past[3].resolution == SWL_UNRESOLVED);
  // Asking changes nothing: the next solve is the one a smoother never asked gives.
  Smoother twin{Options{}};
  for (double t = 1.0; t <= 11.0; t += 1.0) solve_ok(twin, s, t);
  const auto expected = s.out[3];
  solve_ok(sm, s, 11.0);
  CHECK(s.out[3].pose[0] == expected.pose[0]);
  CHECK(s.out[3].pose[2] == expected.pose[2]);
}

TEST_CASE("the selected inverse over the last columns equals the dense inverse there") {
  // A random sparse SPD matrix (a chain plus random couplings), the last k variables ordered
  // last: their block of H⁻¹ from compute_tail against the dense inverse.
  using swarmloc::plugin_common::SparseMatrix;
  const int n = 60, k = 8;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> pick(0, n - 1);
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i + 1 < n; ++i) dense(i + 1, i) = dense(i, i + 1) = u(rng);
  for (int e = 0; e < 40; ++e) {
    const int a = pick(rng), b = pick(rng);
    if (a != b) dense(a, b) = dense(b, a) = u(rng);
  }
  for (int i = 0; i < n; ++i) dense(i, i) = dense.row(i).cwiseAbs().sum() + 1.0;
  // The original numbering shuffled, so that "last" is not simply the matrix's last rows.
  std::vector<int> perm(n);  // original → elimination position
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> p(n);
  for (int i = 0; i < n; ++i) p.indices()(i) = perm[static_cast<std::size_t>(i)];
  const SparseMatrix h = dense.sparseView();
  SparseMatrix hp(n, n);
  hp.selfadjointView<Eigen::Lower>() = h.selfadjointView<Eigen::Lower>().twistedBy(p);
  swarmloc::plugin_common::NaturalLdlt ldlt;
  ldlt.compute(hp);
  REQUIRE(ldlt.info() == Eigen::Success);
  swarmloc::plugin_common::SelectedInverse inv;
  REQUIRE(inv.compute_tail(ldlt, perm, n - k));
  const Eigen::MatrixXd full = dense.inverse();
  std::vector<int> tail;
  for (int i = 0; i < n; ++i)
    if (perm[static_cast<std::size_t>(i)] >= n - k) tail.push_back(i);
  REQUIRE(tail.size() == static_cast<std::size_t>(k));
  double worst = 0.0;
  for (int a : tail)
    for (int b : tail) worst = std::max(worst, std::abs(inv.at(a, b) - full(a, b)));
  CHECK(worst < 1e-12);
  // Not positive definite: refused.
  dense(3, 3) = -1.0;
  const SparseMatrix bad = dense.sparseView();
  hp.selfadjointView<Eigen::Lower>() = bad.selfadjointView<Eigen::Lower>().twistedBy(p);
  ldlt.compute(hp);
  CHECK_FALSE(inv.compute_tail(ldlt, perm, n - k));
}
