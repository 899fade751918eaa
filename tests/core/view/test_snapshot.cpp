// The view's snapshot (core/view/snapshot.hpp) against what the base station published.
#include <catch2/catch.hpp>

#include <map>
#include <memory>

#include "core/base/base_rig.hpp"
#include "swarmloc/base/base_station.hpp"
#include "swarmloc/transport/in_process.hpp"
#include "swarmloc/view/snapshot.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;
using nlohmann::json;

namespace {

using test::unit;

using test::measurement;

const json* unit_of(const json& snapshot, const std::string& id) {
  for (const auto& u : snapshot["units"])
    if (u["id"] == id) return &u;
  return nullptr;
}

// S1 known at the origin facing +x; S2 at (2000, 0) facing -x; S3 at (0, 1500) facing -y.
struct Rig {
  hal::ManualClock clock{hal::TimePoint{std::chrono::seconds{10}}};
  std::shared_ptr<transport::InProcessBus> bus = transport::InProcessBus::create();
  std::unique_ptr<transport::InProcessEndpoint> ep = bus->connect("base");
  std::unique_ptr<transport::InProcessEndpoint> units_ep = bus->connect("S2");
  std::unique_ptr<base::BaseStation> base;
  std::map<std::string, transport::PoseEstimate> received;  // the newest pose per unit

  Rig() {
    base::BaseConfig cfg;
    cfg.units = {unit("S1", {"S2", "S3"}, geometry::Pose2{0, 0, 0}), unit("S2", {"S1"}),
                 unit("S3", {"S1"})};
    base = test::gaussian_base(cfg, *ep, clock);
    REQUIRE(base->start().ok());
    for (const char* id : {"S1", "S2", "S3"})
      REQUIRE(units_ep
                  ->subscribe(transport::MessageKind::pose, id,
                              [this](const transport::Message& m) {
                                const auto& p = std::get<transport::PoseEstimate>(m);
                                received[p.header.unit] = p;
                              })
                  .ok());
  }
  // Consistent readings among the three, stamped at 10.0 s + 0.1 s per reading.
  void measure(std::uint64_t n) {
    const double pi = 3.14159265358979323846;
    for (std::uint64_t i = 0; i < n; ++i) {
      const double t = 10.0 + 0.1 * static_cast<double>(i);
      REQUIRE(units_ep->publish(measurement("S1", "S2", 2 * i, 2000, 0.0, t)).ok());
      REQUIRE(units_ep->publish(measurement("S2", "S1", i, 2000, 0.0, t)).ok());
      REQUIRE(units_ep->publish(measurement("S1", "S3", 2 * i + 1, 1500, pi / 2, t)).ok());
      REQUIRE(units_ep->publish(measurement("S3", "S1", i, 1500, 0.0, t)).ok());
    }
  }
  void step() {
    (void)base->step();
    units_ep->poll(0ms);
  }
  // Five rounds of readings, solved at 10 s and again at 12 s.
  void measure_and_solve() {
    measure(5);
    step();
    clock.advance(2s);
    step();
  }
};

}  // namespace

TEST_CASE("view snapshot: each unit's pose is the one the base published, known units marked") {
  Rig r;
  r.measure_and_solve();
  REQUIRE(r.received.size() == 3);
  view::SnapshotExtras ex;
  ex.now_s = 12.0;
  const json s = view::snapshot_json(*r.base, ex);
  CHECK(s["version"] == view::kSnapshotVersion);
  CHECK(s["source"] == "base");
  CHECK(s["estimator"] == "gaussian");
  CHECK(s["solve_ms"].get<double>() >= 0);
  REQUIRE(s["units"].size() == 3);
  for (const auto& [id, p] : r.received) {
    INFO(id);
    const json* u = unit_of(s, id);
    REQUIRE(u != nullptr);
    const json& pose = (*u)["pose"];
    REQUIRE(pose.is_object());
    CHECK(pose["published"] == true);
    CHECK(pose["seq"] == p.header.seq);
    CHECK(pose["x_mm"].get<double>() == p.x);
    CHECK(pose["y_mm"].get<double>() == p.y);
    CHECK(pose["t_s"].get<double>() == p.header.t);
    CHECK(pose["cov"][0].get<double>() == p.cov[0]);
    CHECK((*u)["known"] == (id == "S1"));
  }
  CHECK((*unit_of(s, "S2"))["pose"]["x_mm"].get<double>() == Approx(2000).margin(5));
  CHECK((*unit_of(s, "S3"))["pose"]["y_mm"].get<double>() == Approx(1500).margin(5));
  // The text the server sends reads back to the same poses within a micrometre.
  const json back = json::parse(view::snapshot_text(s));
  for (const auto& [id, p] : r.received) {
    CHECK((*unit_of(back, id))["pose"]["x_mm"].get<double>() == Approx(p.x).margin(1e-3));
    CHECK((*unit_of(back, id))["pose"]["y_mm"].get<double>() == Approx(p.y).margin(1e-3));
  }
}

TEST_CASE("view snapshot: the recent measurements, the LiDAR schedule now and the link counts") {
  Rig r;
  r.measure_and_solve();
  view::SnapshotExtras ex;
  ex.now_s = 12.0;
  view::SnapshotLimits lim;
  lim.recent_s = 2.5;  // readings stamped 10.0 .. 10.4: those from 9.5 s on
  view::SnapshotBuilder builder(lim);
  json s = builder.build(*r.base, ex);
  CHECK(s["measurements"].size() == 20);
  for (const auto& m : s["measurements"]) {
    CHECK(m["age_s"].get<double>() >= 1.6 - 1e-9);
    CHECK(m["age_s"].get<double>() <= 2.0 + 1e-9);
  }
  CHECK(s["measurements"][0]["age_s"].get<double>() == Approx(1.6));  // newest first
  lim.recent_s = 1.0;
  CHECK(view::SnapshotBuilder(lim).build(*r.base, ex)["measurements"].empty());
  lim.recent_s = 10.0;
  lim.max_lines = 3;
  CHECK(view::SnapshotBuilder(lim).build(*r.base, ex)["measurements"].size() == 3);

  const json& s1 = *unit_of(s, "S1");
  CHECK(s1["link"]["accepted"] == 10);
  CHECK(s1["link"]["window"] == 10);
  CHECK(s1["link"]["missing"] == 0);
  CHECK(s1["link"]["duplicates"] == 0);
  CHECK(s1["targets"] == json{"S2", "S3"});
  // Groups take turns: S1 faces S2 and S3, so they never may fire at the same instant.
  const auto& published = r.base->published_schedules();
  REQUIRE_FALSE(published.empty());
  bool s1_fired = false, other_fired = false;
  for (double t = 12.0; t < 14.0; t += 0.05) {
    ex.now_s = t;
    const json k = builder.build(*r.base, ex);
    const bool a = (*unit_of(k, "S1"))["lidar"]["may_fire"];
    const bool b = (*unit_of(k, "S2"))["lidar"]["may_fire"];
    CHECK_FALSE((a && b));
    s1_fired = s1_fired || a;
    other_fired = other_fired || b;
  }
  CHECK(s1_fired);
  CHECK(other_fired);
  // Rates come from the builder's own samples: nothing new arrives, so 0 per second after the
  // first snapshot, and "last seen" grows with the clock.
  ex.now_s = 15.0;
  const json later = builder.build(*r.base, ex);
  CHECK((*unit_of(later, "S2"))["link"]["rate_hz"].get<double>() == Approx(0));
  CHECK((*unit_of(later, "S2"))["link"]["last_seen_age_s"].get<double>() == Approx(3.0));
  CHECK(later["seq"].get<int>() > s["seq"].get<int>());
  CHECK(later["base"]["accepted"] == 20);
}

TEST_CASE("view snapshot: the simulator's truth gives each unknown unit an error and a history") {
  Rig r;
  r.measure_and_solve();
  view::SnapshotExtras ex;
  ex.source = "sim";
  ex.truth_units = {{"S1", {0, 0, 0}}, {"S2", {2000, 30, 3.1}}, {"S3", {0, 1500, -1.5}}};
  ex.runtime["S2"] = {{"state", "active"}};
  view::SnapshotLimits lim;
  lim.error_points = 3;
  view::SnapshotBuilder builder(lim);
  json s;
  for (int i = 0; i < 6; ++i) {
    ex.now_s = 12.0 + i;
    s = builder.build(*r.base, ex);
  }
  const json& s2 = *unit_of(s, "S2");
  CHECK(s2["truth"]["y_mm"].get<double>() == 30);
  const double err = s2["error_mm"];
  CHECK(err == Approx(std::hypot(r.received["S2"].x - 2000, r.received["S2"].y - 30)));
  REQUIRE(s2["error_history"].size() == 3);  // capped at error_points, the newest kept
  CHECK(s2["error_history"].back()[0].get<double>() == 17.0);
  CHECK(s2["runtime"]["state"] == "active");
  CHECK_FALSE(unit_of(s, "S1")->contains("error_mm"));  // a known unit has nothing to score
  CHECK_FALSE(unit_of(s, "S3")->contains("runtime"));
}

TEST_CASE("view snapshot: before any solve a known unit shows its configured pose, others none") {
  Rig r;
  view::SnapshotExtras ex;
  ex.now_s = 10.0;
  const json s = view::snapshot_json(*r.base, ex);
  CHECK((*unit_of(s, "S1"))["pose"]["published"] == false);
  CHECK((*unit_of(s, "S2"))["pose"].is_null());
  CHECK(s["solve_ms"].is_null());
  CHECK(s["measurements"].empty());
  CHECK((*unit_of(s, "S2"))["link"]["last_seen_age_s"].is_null());
}
