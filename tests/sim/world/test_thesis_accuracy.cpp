// The noise model against the thesis's §5.1.2 figures: with thesis-noise measurements on
// the thesis-5.1 grid, a plain polar-to-Cartesian individual estimate has an RMSE of
// 0.5–1 % of range for Sensor 1 and 0.25–0.75 % for Sensor 2, and fusing both (inverse
// covariance weighting, as eq. 4.41 does) beats either. The estimator here is test code
// only; the project's estimators live in core/estimation.
#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <filesystem>

#include "swarmloc/sim/report.hpp"
#include "swarmloc/sim/scenario.hpp"

using namespace swarmloc::sim;
using swarmloc::geometry::distance;
using swarmloc::geometry::Pose2;
using swarmloc::geometry::wrap_angle;

namespace {

struct Est {
  Eigen::Vector2d p;
  double c[4];  // 2x2 covariance
};

Est polar(Pose2 s, const SyntheticMeasurement& m) {
  const double a = s.phi_rad + m.theta_rad, ca = std::cos(a), sa = std::sin(a);
  const double j[4] = {ca, -m.rho_mm * sa, sa, m.rho_mm * ca};
  const double vr = m.sigma_rho_mm * m.sigma_rho_mm, vt = m.sigma_theta_rad * m.sigma_theta_rad;
  Est e{{s.x_mm + m.rho_mm * ca, s.y_mm + m.rho_mm * sa}, {}};
  e.c[0] = j[0] * j[0] * vr + j[1] * j[1] * vt;
  e.c[1] = e.c[2] = j[0] * j[2] * vr + j[1] * j[3] * vt;
  e.c[3] = j[2] * j[2] * vr + j[3] * j[3] * vt;
  return e;
}

Eigen::Vector2d fuse(const Est& a, const Est& b) {
  auto inv = [](const double* c, double* o) {
    const double d = c[0] * c[3] - c[1] * c[2];
    o[0] = c[3] / d;
    o[1] = -c[1] / d;
    o[2] = -c[2] / d;
    o[3] = c[0] / d;
  };
  double ia[4], ib[4], s[4], is[4];
  inv(a.c, ia);
  inv(b.c, ib);
  for (int i = 0; i < 4; ++i) s[i] = ia[i] + ib[i];
  inv(s, is);
  const double rx = ia[0] * a.p.x() + ia[1] * a.p.y() + ib[0] * b.p.x() + ib[1] * b.p.y();
  const double ry = ia[2] * a.p.x() + ia[3] * a.p.y() + ib[2] * b.p.x() + ib[3] * b.p.y();
  return {is[0] * rx + is[1] * ry, is[2] * rx + is[3] * ry};
}

}  // namespace

TEST_CASE("sim: thesis-5.1 noise gives the thesis's individual and collaborative RMSE bands") {
  auto sc = find_scenario("thesis-5.1", {std::filesystem::path(SWARMLOC_SOURCE_DIR) / "scenarios"});
  REQUIRE(sc.ok());
  const Experiment& e = sc->experiment;
  std::vector<EstimateRecord> recs;
  std::mt19937_64 rng(sc->seed);
  for (std::size_t t = 0; t < sc->trials.size(); ++t) {
    auto w = sc->build_world(t);
    REQUIRE(w.ok());
    const Pose2 s1 = *w->unit_pose("S1"), s2 = *w->unit_pose("S2");
    for (int ix = 0; ix < e.nx; ++ix) {
      for (int iy = 0; iy < e.ny; ++iy) {
        const Eigen::Vector2d truth{e.x0 + ix * e.dx, e.y0 + iy * e.dy};
        REQUIRE(w->place_landmark(e.landmark, truth).ok());
        const std::string group = fmt::format("p{}-{}", ix, iy);
        const std::string trial = sc->trials[t].name;
        for (int k = 0; k < e.measurements_per_position; ++k) {
          auto m1 = synthesize_measurement(*w, "S1", e.landmark, rng);
          auto m2 = synthesize_measurement(*w, "S2", e.landmark, rng);
          REQUIRE(m1.ok());
          REQUIRE(m2.ok());
          const Est e1 = polar(s1, *m1), e2 = polar(s2, *m2);
          const double r1 = distance(s1.position(), truth), r2 = distance(s2.position(), truth);
          recs.push_back({trial, group, "S1", "L1", 0, truth, e1.p, {}, {}, {}, r1});
          recs.push_back({trial, group, "S2", "L1", 0, truth, e2.p, {}, {}, {}, r2});
          recs.push_back({trial,
                          group,
                          "collaborative",
                          "L1",
                          0,
                          truth,
                          fuse(e1, e2),
                          {},
                          {},
                          {},
                          0.5 * (r1 + r2)});
        }
      }
    }
  }
  const auto g = group_rmse(recs);
  const double p1 = *median_rmse_pct(g, "S1"), p2 = *median_rmse_pct(g, "S2"),
               pc = *median_rmse_pct(g, "collaborative");
  INFO("median RMSE % of range: S1 " << p1 << ", S2 " << p2 << ", collaborative " << pc);
  CHECK(p1 >= 0.5);
  CHECK(p1 <= 1.0);
  CHECK(p2 >= 0.25);
  CHECK(p2 <= 0.75);
  CHECK(pc < std::min(p1, p2));
  CHECK(pc >= 0.2);
  CHECK(pc <= 0.5);
  WARN("thesis-5.1 synthetic: median individual RMSE S1 " << p1 << " %, S2 " << p2
                                                          << " %, collaborative " << pc << " %");
}

TEST_CASE("sim: thesis-5.3 noise gives inter-calibration errors of the Table 5.4 order") {
  auto sc = find_scenario("thesis-5.3", {std::filesystem::path(SWARMLOC_SOURCE_DIR) / "scenarios"});
  REQUIRE(sc.ok());
  std::mt19937_64 rng(sc->seed);
  std::vector<InterCalibrationRow> rows;
  for (std::size_t t = 0; t < sc->trials.size(); ++t) {
    auto w = sc->build_world(t);
    REQUIRE(w.ok());
    const Pose2 s1 = *w->unit_pose("S1"), s2 = *w->unit_pose("S2");
    std::vector<Pose2> est;
    for (int k = 0; k < 100; ++k) {
      // One LiDAR at a time (§5.3.1), one measurement from each side per execution.
      // A 1 cm weak-return reading is below the LiDAR's minimum range: a runtime drops it
      // and measures again, so it never reaches the estimate here.
      auto m12 = synthesize_measurement(*w, "S1", "S2", rng);
      auto m21 = synthesize_measurement(*w, "S2", "S1", rng);
      REQUIRE(m12.ok());
      REQUIRE(m21.ok());
      if (m12->weak || m21->weak) {
        --k;
        continue;
      }
      const double w1 = 1 / (m12->sigma_rho_mm * m12->sigma_rho_mm),
                   w2 = 1 / (m21->sigma_rho_mm * m21->sigma_rho_mm);
      const double rho = (w1 * m12->rho_mm + w2 * m21->rho_mm) / (w1 + w2);
      const double a = s1.phi_rad + m12->theta_rad;
      est.push_back({s1.x_mm + rho * std::cos(a), s1.y_mm + rho * std::sin(a),
                     wrap_angle(std::numbers::pi + s1.phi_rad + m12->theta_rad - m21->theta_rad)});
    }
    rows.push_back(
        inter_calibration_row(sc->trials[t].name, est, s2, distance(s1.position(), s2.position())));
  }
  WARN("thesis-5.3 synthetic, N = 100:\n" << inter_calibration_table(rows));
  // Within the 8 m working range. One synthetic reading per side, no tracking: with the
  // thesis units' σθ (configs/sensors, up to ~0.0025 rad at 6.7 m) a share of trial 4's beams
  // land partly off the 53 mm landmark and read long (§5.1.2), 2.0 % here; the full stack
  // (`swarmloc sim --scenario thesis-5.3`) stays under 0.2 %, the thesis 0.6 % (Table 5.4).
  const double bound[] = {0.01, 0.01, 0.01, 0.025};
  for (std::size_t t = 0; t < 4; ++t) {
    INFO(rows[t].trial);
    CHECK(rows[t].position_rmse_mm / rows[t].distance_mm < bound[t]);
    CHECK(rows[t].phi_rmse < 0.006);
  }
}
