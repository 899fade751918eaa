// The `tracker` estimator: a stacked constant-velocity EKF over timestamped
// range-bearing measurements with Mahalanobis gating.
#include <dlfcn.h>
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "tracker.hpp"

using swarmloc::tracker::Options;
using swarmloc::tracker::Tracker;

namespace {

constexpr double kPi = std::numbers::pi;
double wrap(double a) {
  return a - 2.0 * kPi * std::floor((a + kPi) / (2.0 * kPi));
}

struct Pose {
  double x, y, phi;
};

// Two known units watch things move (thesis §5.2: a landmark moving at 0.1 m/s).
struct Scene {
  std::vector<std::string> ids = {"S1", "S2", "U", "L"};
  std::vector<swl_unit> units;
  std::vector<swl_landmark> landmarks;
  std::vector<swl_measurement> measurements;
  std::vector<swl_unit_estimate> unit_out;
  std::vector<swl_landmark_estimate> landmark_out;
  swl_problem problem{};
  swl_solution solution{};
  double sigma_rho = 25.0;
  double sigma_theta = 0.002;

  Scene() {
    units = {{ids[0].c_str(), 1, {0.0, 0.0, 0.5}, {}},
             {ids[1].c_str(), 1, {4000.0, 0.0, 2.0}, {}},
             {ids[2].c_str(), 0, {}, {}}};
    landmarks = {{ids[3].c_str()}};
    unit_out.resize(3);
    landmark_out.resize(1);
  }
  static Pose landmark_at(double t) { return {1500.0 + 100.0 * t, 2500.0 + 30.0 * t, 0.0}; }
  static Pose unit_at(double t) {
    // A unit driving a slow arc while turning at 0.05 rad/s.
    return {2500.0 - 80.0 * t, 4000.0 + 50.0 * t, wrap(-1.0 + 0.05 * t)};
  }
  void add(unsigned from, unsigned to, const Pose& a, const Pose& b, double t,
           std::mt19937_64* rng) {
    std::normal_distribution<double> n01(0.0, 1.0);
    swl_measurement m{};
    m.from = from;
    m.to = to;
    m.rho = std::hypot(b.x - a.x, b.y - a.y);
    m.theta = wrap(std::atan2(b.y - a.y, b.x - a.x) - a.phi);
    if (rng != nullptr) {
      m.rho += sigma_rho * n01(*rng);
      m.theta = wrap(m.theta + sigma_theta * n01(*rng));
    }
    m.sigma_rho = sigma_rho;
    m.sigma_theta = sigma_theta;
    m.t = t;
    measurements.push_back(m);
  }
  Pose known(unsigned i) const { return {units[i].pose[0], units[i].pose[1], units[i].pose[2]}; }
  // 10 Hz: both known units see the landmark and the moving unit; the unit sees both back.
  void record(double t0, double t1, std::mt19937_64* rng) {
    for (double t = t0; t < t1 - 1e-9; t += 0.1) {
      for (unsigned k : {0u, 1u}) {
        add(k, 3, known(k), landmark_at(t), t, rng);
        add(k, 2, known(k), unit_at(t), t, rng);
        add(2, k, unit_at(t), known(k), t + 0.05, rng);
      }
    }
  }
  swl_problem& view(double t) {
    problem = {3,
               units.data(),
               1,
               landmarks.data(),
               static_cast<uint32_t>(measurements.size()),
               measurements.data(),
               t};
    solution = {unit_out.data(), landmark_out.data()};
    return problem;
  }
};

void solve_ok(Tracker& tracker, Scene& s, double t) {
  std::string error;
  const bool ok = tracker.solve(s.view(t), s.solution, error);
  INFO(error);
  REQUIRE(ok);
}

double landmark_nees(const Scene& s, const Pose& truth) {
  const auto& e = s.landmark_out[0];
  const Eigen::Vector2d d(e.position[0] - truth.x, e.position[1] - truth.y);
  const Eigen::Matrix2d c = Eigen::Map<const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(e.cov);
  return d.dot(c.ldlt().solve(d));
}

}  // namespace

TEST_CASE("a landmark moving at 0.1 m/s is tracked within its claimed uncertainty") {
  std::mt19937_64 rng(1);
  double nees_sum = 0.0;
  int count = 0;
  const int runs = 20;
  for (int run = 0; run < runs; ++run) {
    Scene s;
    s.record(0.0, 20.0, &rng);
    Tracker tracker{Options{}};
    solve_ok(tracker, s, 20.0);
    const Pose truth = Scene::landmark_at(20.0);
    const auto& e = s.landmark_out[0];
    REQUIRE(e.resolution == SWL_POSITION_ONLY);
    CHECK(std::hypot(e.position[0] - truth.x, e.position[1] - truth.y) < 40.0);
    nees_sum += landmark_nees(s, truth);
    ++count;
    CHECK(tracker.stats().gated <= 4);  // a 0.1 % gate on ~1200 good measurements
  }
  // Mean NEES of 20 independent runs; χ²(40)/20 has its 99.9 % quantile at about 3.7.
  CHECK(nees_sum / count < 3.7);
  CHECK(nees_sum / count > 0.8);
}

TEST_CASE("a moving unit is tracked in position and heading, including its turn") {
  std::mt19937_64 rng(2);
  Scene s;
  s.record(0.0, 15.0, &rng);
  Tracker tracker{Options{}};
  solve_ok(tracker, s, 15.0);
  const Pose truth = Scene::unit_at(15.0);
  const auto& e = s.unit_out[2];
  REQUIRE(e.resolution == SWL_FULL_POSE);
  CHECK(std::hypot(e.pose[0] - truth.x, e.pose[1] - truth.y) < 40.0);
  CHECK(std::abs(wrap(e.pose[2] - truth.phi)) < 0.005);
  CHECK(e.cov[8] > 0.0);
  CHECK(e.cov[8] < 0.005 * 0.005);
  // Known units pass through unchanged.
  CHECK(s.unit_out[0].resolution == SWL_FULL_POSE);
  CHECK(s.unit_out[0].pose[2] == 0.5);
}

TEST_CASE("the estimate is predicted forward to the requested time") {
  Scene s;
  s.record(0.0, 10.0, nullptr);
  Tracker tracker{Options{}};
  solve_ok(tracker, s, 9.95);
  const double x_now = s.landmark_out[0].position[0];
  const double var_now = s.landmark_out[0].cov[0];
  solve_ok(tracker, s, 14.95);  // nothing new: only prediction
  // 5 s at the estimated 100 mm/s.
  CHECK(s.landmark_out[0].position[0] - x_now == Approx(500.0).margin(10.0));
  CHECK(s.landmark_out[0].cov[0] > var_now);
  CHECK(tracker.stats().stale == s.measurements.size());
}

TEST_CASE("feeding overlapping windows fuses each measurement once, as one batch does") {
  std::mt19937_64 rng(3);
  Scene all;
  all.record(0.0, 12.0, &rng);
  Tracker batch{Options{}};
  solve_ok(batch, all, 12.0);

  Scene windowed;
  Tracker incremental{Options{}};
  // Windows of 4 s, sliding by 2 s: every measurement is offered twice.
  for (double start = -2.0; start < 12.0; start += 2.0) {
    windowed.measurements.clear();
    for (const auto& m : all.measurements) {
      if (m.t >= start && m.t < start + 4.0) windowed.measurements.push_back(m);
    }
    solve_ok(incremental, windowed, std::min(start + 4.0, 12.0));
  }
  CHECK(incremental.stats().fused == batch.stats().fused);
  CHECK(windowed.landmark_out[0].position[0] ==
        Approx(all.landmark_out[0].position[0]).margin(1e-6));
  CHECK(windowed.unit_out[2].pose[2] == Approx(all.unit_out[2].pose[2]).margin(1e-9));
}

TEST_CASE("outliers are gated out: missed-landmark ranges and 1 cm weak returns") {
  std::mt19937_64 rng(4);
  Scene clean;
  clean.record(0.0, 10.0, &rng);
  Scene dirty = clean;
  int injected = 0;
  for (std::size_t k = 10; k < dirty.measurements.size(); k += 17) {
    dirty.measurements[k].rho = (k % 2 == 0) ? dirty.measurements[k].rho + 2000.0 : 63.0;
    ++injected;
  }
  Tracker a{Options{}};
  Tracker b{Options{}};
  solve_ok(a, clean, 10.0);
  solve_ok(b, dirty, 10.0);
  CHECK(b.stats().gated >= static_cast<std::uint64_t>(injected));
  CHECK(b.stats().gated <= static_cast<std::uint64_t>(injected) + 3);
  const auto& lc = clean.landmark_out[0];
  const auto& ld = dirty.landmark_out[0];
  CHECK(std::hypot(lc.position[0] - ld.position[0], lc.position[1] - ld.position[1]) < 5.0);
  // Without a gate (threshold huge) the same outliers drag the track off.
  Options open;
  open.gate = 1e12;
  Tracker c{open};
  Scene dirty2 = dirty;
  solve_ok(c, dirty2, 10.0);
  CHECK(c.stats().gated == 0);
  const auto& lo = dirty2.landmark_out[0];
  CHECK(std::hypot(lc.position[0] - lo.position[0], lc.position[1] - lo.position[1]) > 20.0);
}

TEST_CASE("a track started on an outlier is restarted after repeated rejections") {
  Scene s;
  s.record(0.0, 5.0, nullptr);
  // The very first landmark reading is a missed-landmark range: 3 m too long.
  for (auto& m : s.measurements) {
    if (m.to == 3) {
      m.rho += 3000.0;
      break;
    }
  }
  Tracker tracker{Options{}};
  solve_ok(tracker, s, 5.0);
  CHECK(tracker.stats().reinitialised == 1);
  const Pose truth = Scene::landmark_at(5.0);
  CHECK(std::hypot(s.landmark_out[0].position[0] - truth.x,
                   s.landmark_out[0].position[1] - truth.y) < 5.0);
}

TEST_CASE("nodes nobody can see are unresolved, a unit seen but blind is position only") {
  Scene s;
  s.units[2].known = 0;
  s.add(0, 2, s.known(0), Scene::unit_at(0), 0.0, nullptr);
  Tracker tracker{Options{}};
  solve_ok(tracker, s, 0.0);
  CHECK(s.unit_out[2].resolution == SWL_POSITION_ONLY);
  CHECK(s.unit_out[2].cov[8] == 0.0);
  CHECK(s.landmark_out[0].resolution == SWL_UNRESOLVED);
}

TEST_CASE("tracker input and params errors name the field") {
  Scene s;
  s.record(0.0, 0.2, nullptr);
  s.measurements[1].t = std::nan("");
  Tracker tracker{Options{}};
  std::string error;
  CHECK_FALSE(tracker.solve(s.view(1.0), s.solution, error));
  CHECK(error == "measurement 1: t is not finite");
  Options o;
  CHECK_FALSE(swarmloc::tracker::parse_options(R"({"gate": -1})", o, error));
  CHECK(error.find("params.gate") != std::string::npos);
  CHECK_FALSE(swarmloc::tracker::parse_options(R"({"speed": 1})", o, error));
  CHECK(error.find("params.speed") != std::string::npos);
  CHECK(swarmloc::tracker::parse_options(R"({"accel_noise": 100, "reinit_after": 3})", o, error));
  CHECK(o.accel_noise == 100.0);
  CHECK(o.reinit_after == 3);
}

TEST_CASE("the tracker plugin loads by file name and keeps state between calls") {
  const std::string path =
      std::string(SWARMLOC_BINARY_DIR) + "/plugins/libswarmloc_estimator_tracker.so";
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  INFO(path);
  REQUIRE(handle != nullptr);
  auto entry =
      reinterpret_cast<swl_estimator_entry_fn>(dlsym(handle, SWARMLOC_ESTIMATOR_ENTRY_POINT));
  REQUIRE(entry != nullptr);
  const swl_estimator_api* api = entry();
  CHECK(api->abi_version == SWARMLOC_ESTIMATOR_ABI_VERSION);
  CHECK(std::string(api->name) == "tracker");
  CHECK(api->create(R"({"gate": "wide"})") == nullptr);
  CHECK(std::string(api->last_error(nullptr)).find("params.gate") != std::string::npos);
  swl_estimator* est = api->create("{}");
  REQUIRE(est != nullptr);
  Scene s;
  s.record(0.0, 2.0, nullptr);
  CHECK(api->solve(est, &s.view(2.0), &s.solution) == 0);
  const double first = s.landmark_out[0].position[0];
  s.measurements.clear();
  CHECK(api->solve(est, &s.view(4.0), &s.solution) == 0);  // no data: prediction only
  CHECK(s.landmark_out[0].position[0] == Approx(first + 200.0).margin(15.0));
  api->destroy(est);
  dlclose(handle);
}

TEST_CASE(
    "with velocity mean reversion a starved track travels at most v·tau instead of coasting on") {
  Scene s;
  s.record(0.0, 10.0, nullptr);
  Options damped;
  damped.velocity_tau_s = 8.0;
  Tracker cv{Options{}}, ou{damped};
  solve_ok(cv, s, 9.95);
  const double x0 = s.landmark_out[0].position[0];
  solve_ok(ou, s, 9.95);
  const double x0_ou = s.landmark_out[0].position[0];
  CHECK(x0_ou == Approx(x0).margin(20.0));  // while updated, both follow the landmark
  solve_ok(cv, s, 49.95);
  const double cv_travel = s.landmark_out[0].position[0] - x0;
  solve_ok(ou, s, 49.95);
  const double ou_travel = s.landmark_out[0].position[0] - x0_ou;
  CHECK(cv_travel == Approx(4000.0).margin(50.0));  // 40 s at 100 mm/s
  CHECK(ou_travel ==
        Approx(100.0 * 8.0 * (1 - std::exp(-5.0))).margin(60.0));  // v·τ·(1 − e^(−40/8))
  std::string error;
  Options o;
  CHECK_FALSE(swarmloc::tracker::parse_options(R"({"velocity_tau_s": -1})", o, error));
  CHECK(error == "params.velocity_tau_s: expected a finite number > 0");
  REQUIRE(swarmloc::tracker::parse_options(R"({"velocity_tau_s": 8})", o, error));
  CHECK(o.velocity_tau_s == 8.0);
}

TEST_CASE(
    "an untracked unit that ranges two placed units is placed with its heading (two-point "
    "alignment)") {
  Scene s;
  const Pose u{1800.0, 3000.0, 0.7};
  std::mt19937_64 rng(5);
  // U ranges S1, then S2 one second later; nobody ranges U.
  s.add(2, 0, u, s.known(0), 1.0, &rng);
  s.add(2, 1, u, s.known(1), 2.0, &rng);
  Tracker tracker{Options{}};
  solve_ok(tracker, s, 2.0);
  REQUIRE(s.unit_out[2].resolution == SWL_FULL_POSE);
  CHECK(tracker.stats().bootstrapped == 1);
  const auto& e = s.unit_out[2];
  const Eigen::Vector3d d(e.pose[0] - u.x, e.pose[1] - u.y, wrap(e.pose[2] - u.phi));
  const Eigen::Matrix3d c = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(e.cov);
  CHECK(std::hypot(d.x(), d.y()) < 100.0);
  CHECK(std::abs(d.z()) < 0.02);
  CHECK(d.dot(c.ldlt().solve(d)) < 16.27);  // χ²(3) at 0.999: the claimed covariance holds
  // Once placed, its readings update it like any other (EKF): the next ones are fused.
  s.add(2, 0, u, s.known(0), 2.5, &rng);
  solve_ok(tracker, s, 2.5);
  CHECK(tracker.stats().fused == 2);
}

TEST_CASE("two readings that disagree with the targets' distance do not place a unit") {
  Scene s;
  const Pose u{1800.0, 3000.0, 0.7};
  s.add(2, 0, u, s.known(0), 1.0, nullptr);
  s.add(2, 1, u, s.known(1), 1.2, nullptr);
  s.measurements[1].rho += 600.0;  // e.g. a wrong identification: not S2's range
  Tracker tracker{Options{}};
  solve_ok(tracker, s, 1.2);
  CHECK(s.unit_out[2].resolution == SWL_UNRESOLVED);
  CHECK(tracker.stats().bootstrapped == 0);
  CHECK(tracker.stats().unusable == 2);
  // Readings further apart than bootstrap_window_s are not paired either.
  Scene late;
  late.add(2, 0, u, late.known(0), 1.0, nullptr);
  late.add(2, 1, u, late.known(1), 5.0, nullptr);
  Options o;
  o.bootstrap_window_s = 3.0;
  Tracker t2{o};
  solve_ok(t2, late, 5.0);
  CHECK(late.unit_out[2].resolution == SWL_UNRESOLVED);
}

TEST_CASE(
    "a unit's reading kept before anyone placed it fixes its heading once someone does (replay)") {
  const Pose u{1800.0, 3000.0, 0.7};
  for (double window : {3.0, 0.0}) {
    Scene s;
    // U ranges S1 first (no track of U yet: nothing to fuse it into), then S1 ranges U.
    s.add(2, 0, u, s.known(0), 1.0, nullptr);
    s.add(0, 2, s.known(0), u, 1.5, nullptr);
    Options o;
    o.bootstrap_window_s = window;
    Tracker tracker{o};
    solve_ok(tracker, s, 1.5);
    if (window > 0) {
      REQUIRE(s.unit_out[2].resolution == SWL_FULL_POSE);
      CHECK(tracker.stats().replayed == 1);
      CHECK(std::abs(wrap(s.unit_out[2].pose[2] - u.phi)) < 0.01);
    } else {
      CHECK(s.unit_out[2].resolution == SWL_POSITION_ONLY);  // off: the early reading is lost
      CHECK(tracker.stats().replayed == 0);
    }
  }
}

TEST_CASE("a track starved past drop_sigma_mm is dropped: unresolved, not a guess metres off") {
  Scene s;
  s.record(0.0, 5.0, nullptr);
  Options o;
  o.drop_sigma_mm = 1500.0;
  Tracker tracker{o};
  solve_ok(tracker, s, 5.0);
  REQUIRE(s.landmark_out[0].resolution == SWL_POSITION_ONLY);
  // Only the unit is seen from now on: the landmark's σ grows with time until it goes.
  for (double t = 5.0; t < 40.0; t += 0.5) s.add(0, 2, s.known(0), Scene::unit_at(t), t, nullptr);
  solve_ok(tracker, s, 40.0);
  CHECK(s.landmark_out[0].resolution == SWL_UNRESOLVED);
  CHECK(tracker.stats().dropped == 1);
  CHECK(s.unit_out[2].resolution != SWL_UNRESOLVED);
  std::string error;
  CHECK_FALSE(swarmloc::tracker::parse_options(R"({"drop_sigma_mm": -1})", o, error));
  CHECK(error == "params.drop_sigma_mm: expected a finite number >= 0 (0 turns it off)");
  CHECK_FALSE(swarmloc::tracker::parse_options(R"({"bootstrap_window_s": "3"})", o, error));
  CHECK(error == "params.bootstrap_window_s: expected a finite number >= 0 (0 turns it off)");
  REQUIRE(swarmloc::tracker::parse_options(R"({"bootstrap_window_s": 0, "drop_sigma_mm": 2000})", o,
                                           error));
  CHECK(o.bootstrap_window_s == 0.0);
  CHECK(o.drop_sigma_mm == 2000.0);
}

namespace {

// A differential-drive robot (the swarm's): it drives along its heading at 100 mm/s and turns
// on the spot at 0.6 rad/s, here a quarter turn at t = 20 s.
Pose diff_drive_at(double t) {
  const double phi0 = 0.3, turn = kPi / 2, rate = 0.6, t_turn = 20.0,
               t_turned = t_turn + turn / rate;
  const double x0 = 1500.0, y0 = 1500.0, v = 100.0;
  if (t <= t_turn) return {x0 + v * t * std::cos(phi0), y0 + v * t * std::sin(phi0), phi0};
  const double xt = x0 + v * t_turn * std::cos(phi0), yt = y0 + v * t_turn * std::sin(phi0);
  if (t <= t_turned) return {xt, yt, phi0 + rate * (t - t_turn)};
  const double phi = phi0 + turn;
  return {xt + v * (t - t_turned) * std::cos(phi), yt + v * (t - t_turned) * std::sin(phi), phi};
}

struct GapErrors {
  double position_rms = 0.0;  // at the end of each straight 4 s gap between visits, predicted
  double heading_rms = 0.0;
  double last_position = 0.0;  // after the last visit
};

// Visits like the swarm's: for 1 s in every 5 s, S1 ranges U and U ranges S2 at 10 Hz; in
// between nobody sees U, and the estimate is only predicted.
GapErrors visit_gaps(const Options& o) {
  std::mt19937_64 rng(11);
  Scene s;
  Tracker tracker{o};
  double pos = 0.0, head = 0.0;
  int gaps = 0;
  for (int visit = 0; visit < 8; ++visit) {
    const double t0 = 5.0 * visit;
    // The gap that just ended, once the track has settled; not the one with the quarter turn
    // (nobody saw it: any model is a quarter turn off until the next visit).
    if (visit >= 2 && visit != 5) {
      solve_ok(tracker, s, t0);
      const Pose truth = diff_drive_at(t0);
      const auto& e = s.unit_out[2];
      pos += std::pow(std::hypot(e.pose[0] - truth.x, e.pose[1] - truth.y), 2);
      head += std::pow(wrap(e.pose[2] - truth.phi), 2);
      ++gaps;
    }
    for (double t = t0; t < t0 + 1.0 - 1e-9; t += 0.1) {
      s.add(0, 2, s.known(0), diff_drive_at(t), t, &rng);
      s.add(2, 1, diff_drive_at(t + 0.05), s.known(1), t + 0.05, &rng);
    }
  }
  solve_ok(tracker, s, 36.0);
  const Pose truth = diff_drive_at(36.0);
  GapErrors g;
  g.position_rms = std::sqrt(pos / gaps);
  g.heading_rms = std::sqrt(head / gaps);
  g.last_position = std::hypot(s.unit_out[2].pose[0] - truth.x, s.unit_out[2].pose[1] - truth.y);
  return g;
}

}  // namespace

TEST_CASE(
    "a differential-drive unit holds its line between visits with the nonholonomic constraint, "
    "turns included") {
  Options free;
  free.velocity_tau_s = 20.0;
  free.heading_noise = 0.1;  // the swarm's: heading free enough for 0.6 rad/s turns
  Options drive = free;
  drive.nonholonomic_noise = 1000.0;
  const GapErrors a = visit_gaps(free), b = visit_gaps(drive);
  INFO("without: " << a.position_rms << " mm, " << a.heading_rms << " rad; with: " << b.position_rms
                   << " mm, " << b.heading_rms << " rad, " << b.last_position
                   << " mm after the turn");
  // Between visits the free heading and velocity wander apart (the model lets the robot slide
  // sideways); tied together the track keeps to its line. (Here 157 mm without, 69 mm with.)
  CHECK(b.position_rms < 0.6 * a.position_rms);
  CHECK(b.last_position < 40.0);  // the quarter turn at 20 s did not derail it
  std::string error;
  Options o;
  REQUIRE(swarmloc::tracker::parse_options(R"({"nonholonomic_noise": 1000})", o, error));
  CHECK(o.nonholonomic_noise == 1000.0);
  CHECK_FALSE(swarmloc::tracker::parse_options(R"({"nonholonomic_noise": -1})", o, error));
  CHECK(error == "params.nonholonomic_noise: expected a finite number >= 0 (0 turns it off)");
}

TEST_CASE(
    "a unit that slid round an anchor is restarted by the readings of it, though its own keep "
    "fusing") {
  // One range and bearing from U to the anchor S1 fits a whole circle of (position, heading)
  // around S1. U's track sits at W on that circle, a quarter turn from the truth P: its own
  // readings of S1 fit W as well as P, and only S2's readings of U tell them apart.
  Scene s;
  const Pose s1 = s.known(0);
  const Pose p{2000.0, 2500.0, 0.4};
  const double r = std::hypot(p.x - s1.x, p.y - s1.y),
               a = std::atan2(p.y - s1.y, p.x - s1.x) + kPi / 2;
  const Pose w{s1.x + r * std::cos(a), s1.y + r * std::sin(a), wrap(p.phi + kPi / 2)};
  std::mt19937_64 rng(12);
  for (double t = 0.0; t < 2.0; t += 0.1) {  // S1 took something at W for U (a wrong look)
    s.add(0, 2, s1, w, t, &rng);
    s.add(2, 0, w, s1, t + 0.05, &rng);
  }
  for (double t = 2.0; t < 6.0; t += 0.1) {  // the truth: U ranges S1, S2 ranges U, in turn
    s.add(2, 0, p, s1, t, &rng);
    s.add(1, 2, s.known(1), p, t + 0.05, &rng);
  }
  Options o;
  o.reinit_after = 5;
  Tracker tracker{o};
  solve_ok(tracker, s, 6.0);
  const auto& e = s.unit_out[2];
  INFO("U at " << e.pose[0] << ", " << e.pose[1] << "; truth " << p.x << ", " << p.y);
  CHECK(tracker.stats().reinitialised >= 1);
  CHECK(std::hypot(e.pose[0] - p.x, e.pose[1] - p.y) < 100.0);
  CHECK(e.resolution == SWL_FULL_POSE);
  CHECK(std::abs(wrap(e.pose[2] - p.phi)) < 0.05);
}

TEST_CASE(
    "a heading grown vague between visits restarts from the next reading, a quarter turn "
    "included") {
  Scene s;
  const Pose before{2000.0, 2500.0, 0.4}, after{2000.0, 2500.0, 0.4 + kPi / 2};
  std::mt19937_64 rng(13);
  for (double t = 0.0; t < 2.0; t += 0.1) {
    s.add(0, 2, s.known(0), before, t, &rng);
    s.add(2, 1, before, s.known(1), t + 0.05, &rng);
  }
  Options o;
  o.heading_noise = 0.1;  // the swarm's: 8 s unseen leave the heading σ well past 0.5 rad
  Tracker tracker{o};
  solve_ok(tracker, s, 2.0);
  REQUIRE(s.unit_out[2].resolution == SWL_FULL_POSE);
  CHECK(tracker.stats().headings_restarted == 0);
  // Unseen for 8 s, U turned a quarter turn on the spot; then it ranges S2 again.
  for (double t = 10.0; t < 11.0; t += 0.1) {
    s.add(0, 2, s.known(0), after, t, &rng);
    s.add(2, 1, after, s.known(1), t + 0.05, &rng);
  }
  solve_ok(tracker, s, 11.0);
  CHECK(tracker.stats().headings_restarted == 1);
  REQUIRE(s.unit_out[2].resolution == SWL_FULL_POSE);
  CHECK(std::abs(wrap(s.unit_out[2].pose[2] - after.phi)) < 0.01);
  CHECK(tracker.stats().gated <= 1);
}

TEST_CASE(
    "the nonholonomic constraint waits for a pinned heading: none through a long unseen gap") {
  // About a heading σ past 0.2 rad the update could turn a heading back to front (no sideways
  // speed holds either way), so it is skipped until readings pin the heading again.
  Options o;
  o.heading_noise = 0.1;
  o.nonholonomic_noise = 1000.0;
  Tracker tracker{o};
  Scene s;
  std::mt19937_64 rng(14);
  for (double t = 0.0; t < 2.0; t += 0.1) {
    s.add(0, 2, s.known(0), diff_drive_at(t), t, &rng);
    s.add(2, 1, diff_drive_at(t + 0.05), s.known(1), t + 0.05, &rng);
  }
  solve_ok(tracker, s, 2.0);
  const auto pinned = tracker.stats().constraints;
  CHECK(pinned > 10);  // 0.1 s apart while the visit lasts: each step fused
  // 10 s with nobody seeing U: 40 steps of 0.25 s, then a reading of the landmark (not of U)
  // moves the filter on. Within a second or so U's heading σ passes 0.2 rad.
  s.add(0, 3, s.known(0), Scene::landmark_at(12.0), 12.0, &rng);
  solve_ok(tracker, s, 12.0);
  const auto gap = tracker.stats().constraints - pinned;
  INFO(gap << " of 40 steps constrained");
  CHECK(gap > 0);
  CHECK(gap < 10);
}
