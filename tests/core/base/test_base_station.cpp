#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>

#include "base_rig.hpp"
#include "swarmloc/base/base_station.hpp"
#include "swarmloc/transport/codec.hpp"
#include "swarmloc/transport/in_process.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;

namespace {

using test::unit;

// Stamped 10.0 s + 0.1 s per sequence number.
transport::Measurement meas(std::string from, std::string to, std::uint64_t seq, double rho,
                            double theta, std::uint64_t epoch = 1) {
  return test::measurement(std::move(from), std::move(to), seq, rho, theta,
                           10.0 + 0.1 * static_cast<double>(seq), epoch);
}

}  // namespace

TEST_CASE("LiDAR groups: units that aim at each other never share a group") {
  const auto g = base::lidar_groups(
      {unit("S1", {"S2"}), unit("S2", {"S1"}), unit("S3", {"L1"}), unit("S4", {"S3"})});
  REQUIRE(g.size() == 2);
  CHECK(g[0] == std::vector<std::string>{"S1", "S3", "S4"});
  CHECK(g[1] == std::vector<std::string>{"S2"});
  // Units measuring only a landmark may all fire together.
  CHECK(base::lidar_groups({unit("S1", {"L1"}), unit("S2", {"L1"})}).size() == 1);
}

TEST_CASE(
    "assigned schedule: a pair that ranges each other takes turns, every other target is open all "
    "the time") {
  hal::ManualClock clock;
  auto bus = transport::InProcessBus::create();
  auto ep = bus->connect("base");
  base::BaseConfig cfg;
  cfg.assignment.enabled = true;
  cfg.assignment.targets_per_unit = 2;
  // S1 and S2 range each other; S1 ranges S3, which does not range it back; S3 ranges S4, and
  // S4 has no list (it cycles over everything, so it may face anyone); S5 has no list either.
  cfg.units = {unit("S1", {"S2", "S3"}), unit("S2", {"S1"}), unit("S3", {"S4"}), unit("S4", {}),
               unit("S5", {})};
  auto b = test::gaussian_base(cfg, *ep, clock);
  std::map<std::string, std::vector<transport::Schedule>> got;
  std::vector<std::unique_ptr<transport::InProcessEndpoint>> eps;
  for (const auto& u : cfg.units) {
    eps.push_back(bus->connect(u.id));
    test::record_schedules(*eps.back(), u.id, got[u.id]);
  }
  REQUIRE(b->start().ok());
  (void)b->step();
  for (auto& e : eps) e->poll(0ms);
  auto slots = [&](const std::string& unit_id, const std::string& target) {
    REQUIRE_FALSE(got[unit_id].empty());
    std::vector<transport::ScheduleSlot> out;
    for (const auto& s : got[unit_id].back().slots)
      if (s.target == target) out.push_back(s);
    return out;
  };
  auto overlap = [](const std::vector<transport::ScheduleSlot>& a,
                    const std::vector<transport::ScheduleSlot>& c) {
    for (const auto& x : a)
      for (const auto& y : c)
        if (x.start < y.end && y.start < x.end) return true;
    return false;
  };
  auto open_time = [](const std::vector<transport::ScheduleSlot>& a) {
    double t = 0;
    for (const auto& x : a) t += x.end - x.start;
    return t;
  };
  const double horizon = cfg.slot_s * cfg.horizon_slots;
  const auto s1_s2 = slots("S1", "S2"), s2_s1 = slots("S2", "S1");
  CHECK_FALSE(overlap(s1_s2, s2_s1));
  CHECK(open_time(s1_s2) == Approx(0.45 * horizon));  // every other slot, less its 10 % guard
  CHECK(open_time(s2_s1) == Approx(0.45 * horizon));
  CHECK(open_time(slots("S1", "S3")) == Approx(horizon));  // S3 never aims at S1
  const auto s3_s4 = slots("S3", "S4"), s4_any = slots("S4", ""), s5_any = slots("S5", "");
  CHECK_FALSE(s3_s4.empty());
  CHECK_FALSE(s4_any.empty());
  CHECK_FALSE(s5_any.empty());
  CHECK_FALSE(overlap(s3_s4, s4_any));
  CHECK_FALSE(overlap(s4_any, s5_any));  // two units without a list never fire together
}

TEST_CASE("the start line names the LiDAR turns the base will run") {
  hal::ManualClock clock;
  auto bus = transport::InProcessBus::create();
  auto ep = bus->connect("base");
  auto start_line = [&](const base::BaseConfig& cfg) {
    std::string line;
    auto b = test::gaussian_base(cfg, *ep, clock,
                                 [&](log::LogLevel, std::string_view, std::string_view msg) {
                                   if (msg.starts_with("started:")) line = msg;
                                 });
    REQUIRE(b->start().ok());
    return line;
  };
  base::BaseConfig cfg;
  cfg.units = {unit("S1", {"S2"}), unit("S2", {"S1"})};
  CHECK_THAT(start_line(cfg), Catch::Contains("LiDAR groups [S1] [S2]"));
  cfg.assignment.enabled = true;  // the groups are not used: say what is
  const auto assigned = start_line(cfg);
  CHECK_THAT(assigned, Catch::Contains("LiDAR turns per assigned facing pair"));
  CHECK_THAT(assigned, !Catch::Contains("groups"));
  cfg.schedule_enabled = false;
  CHECK_THAT(start_line(cfg), Catch::Contains("LiDAR unscheduled"));
}

TEST_CASE("base.yaml errors name the file and key") {
  auto r = base::parse_base_config("units: [{id: S1, known: true}]\n", "base.yaml");
  REQUIRE_FALSE(r.ok());
  CHECK_THAT(r.error().message, Catch::Contains("base.yaml:1: units[0].pose"));
  auto r2 = base::parse_base_config("units: [{id: S1, targets: [S9]}]\n", "base.yaml");
  REQUIRE_FALSE(r2.ok());
  CHECK_THAT(r2.error().message, Catch::Contains("units[0].targets[0]"));
  auto r3 = base::parse_base_config("rate_hz: fast\nunits: [{id: S1}]\n", "base.yaml");
  REQUIRE_FALSE(r3.ok());
  CHECK_THAT(r3.error().message,
             Catch::Contains("base.yaml:1: rate_hz: expected a number, got 'fast'"));
  auto ok = base::parse_base_config(
      "swarm: lab\nestimator: {plugin: joint}\nschedule: {slot_s: 0.25}\nunits: [{id: S1, pose: "
      "[0, 0, 0], targets: [S2]}, {id: S2}]\n",
      "base.yaml");
  REQUIRE(ok.ok());
  CHECK(ok->estimator.plugin == "joint");
  CHECK(ok->units[0].pose.has_value());
  CHECK_FALSE(ok->units[1].pose.has_value());
  CHECK(ok->slot_s == Approx(0.25));
}

TEST_CASE(
    "base.yaml transport.connect_timeout_s: 30 s unless given, 0 waits forever, a bad value names "
    "file and key") {
  const std::string units = "units: [{id: S1}]\n";
  auto d = base::parse_base_config(units, "base.yaml");
  REQUIRE(d.ok());
  CHECK(d->transport.connect_timeout_s == Approx(30.0));
  auto z = base::parse_base_config("transport: {kind: mqtt, connect_timeout_s: 0}\n" + units,
                                   "base.yaml");
  REQUIRE(z.ok());
  CHECK(z->transport.connect_timeout_s == 0.0);
  auto f = base::parse_base_config("transport: {connect_timeout_s: 2.5}\n" + units, "base.yaml");
  REQUIRE(f.ok());
  CHECK(f->transport.connect_timeout_s == Approx(2.5));
  for (const std::string bad : {"-1", "soon", ".inf", "[1, 2]"}) {
    auto c = base::parse_base_config("transport: {connect_timeout_s: " + bad + "}\n" + units,
                                     "base.yaml");
    INFO(bad);
    REQUIRE_FALSE(c.ok());
    CHECK_THAT(c.error().message, Catch::Contains("base.yaml:1: transport.connect_timeout_s"));
  }
}

TEST_CASE(
    "the base counts every measurement once, drops duplicates and publishes poses and schedules") {
  hal::ManualClock clock(hal::TimePoint{std::chrono::seconds{10}});  // the readings' own time
  auto bus = transport::InProcessBus::create();
  auto ep = bus->connect("base");
  auto unit_ep = bus->connect("S2");
  base::BaseConfig cfg;
  cfg.units = {unit("S1", {"S2"}, geometry::Pose2{0, 0, 0}), unit("S2", {"S1"})};
  auto base_station = test::gaussian_base(cfg, *ep, clock);
  base::BaseStation& b = *base_station;
  REQUIRE(b.start().ok());
  std::vector<transport::PoseEstimate> poses;
  std::vector<transport::Schedule> schedules;
  REQUIRE(unit_ep
              ->subscribe(transport::MessageKind::pose, "S2",
                          [&](const transport::Message& m) {
                            poses.push_back(std::get<transport::PoseEstimate>(m));
                          })
              .ok());
  test::record_schedules(*unit_ep, "S2", schedules);
  // S2 stands at (2000, 0) facing -x: S1 sees it at 0 rad, S2 sees S1 at 0 rad.
  for (std::uint64_t i = 0; i < 5; ++i) {
    REQUIRE(unit_ep->publish(meas("S1", "S2", i, 2000, 0.0)).ok());
    REQUIRE(unit_ep->publish(meas("S2", "S1", i, 2000, 0.0)).ok());
  }
  REQUIRE(unit_ep->publish(meas("S1", "S2", 3, 2000, 0.0)).ok());  // a resend after a reconnect
  REQUIRE(unit_ep->publish(meas("S9", "S1", 0, 2000, 0.0)).ok());  // not in the config
  (void)b.step();
  CHECK(b.stats().accepted == 10);
  CHECK(b.stats().duplicates == 1);
  CHECK(b.stats().unknown_unit == 1);
  CHECK(b.window().size() == 10);
  clock.advance(2s);
  (void)b.step();
  unit_ep->poll(0ms);
  REQUIRE(b.last_solution().has_value());
  REQUIRE_FALSE(poses.empty());
  CHECK(poses.back().x == Approx(2000).margin(5));
  CHECK(poses.back().y == Approx(0).margin(5));
  CHECK(std::abs(std::remainder(poses.back().phi - std::numbers::pi, 2 * std::numbers::pi)) < 0.01);
  CHECK(poses.back().has_orientation);
  REQUIRE_FALSE(schedules.empty());
  // S1 and S2 face each other: S2's slots never overlap S1's group and leave guards.
  for (const auto& s : schedules.back().slots) CHECK(s.end - s.start < cfg.slot_s);
}

TEST_CASE("the base's sliding window forgets measurements older than window_s before it solves") {
  hal::ManualClock clock(hal::TimePoint{std::chrono::seconds{13}});
  auto bus = transport::InProcessBus::create();
  auto ep = bus->connect("base");
  auto unit_ep = bus->connect("S1");
  base::BaseConfig cfg;
  cfg.window_s = 3;  // a moving swarm: where a unit was 3 s ago is not where it is
  cfg.units = {unit("S1", {"S2"}, geometry::Pose2{0, 0, 0}), unit("S2", {"S1"})};
  auto base_station = test::gaussian_base(cfg, *ep, clock);
  base::BaseStation& b = *base_station;
  REQUIRE(b.start().ok());
  REQUIRE(unit_ep->publish(meas("S1", "S2", 0, 2000, 0.0)).ok());   // t = 10.0 s
  REQUIRE(unit_ep->publish(meas("S1", "S2", 30, 3000, 0.0)).ok());  // t = 13.0 s
  ep->poll(0ms);
  REQUIRE(b.window().size() == 2);
  clock.advance(1500ms);  // now 14.5 s: the horizon is 11.5 s
  auto s = b.solve_now();
  REQUIRE(s.ok());
  REQUIRE(b.window().size() == 1);
  CHECK(b.window().front().header.seq == 30);
  CHECK(b.stats().window_evicted == 1);
  CHECK(b.last_problem().measurements.size() == 1);
}

TEST_CASE(
    "a unit's bogus sequence number is dropped, logged and counted, its real next ones "
    "are accepted") {
  hal::ManualClock clock(hal::TimePoint{std::chrono::seconds{10}});
  auto bus = transport::InProcessBus::create();
  auto ep = bus->connect("base");
  auto unit_ep = bus->connect("S1");
  base::BaseConfig cfg;
  cfg.units = {unit("S1", {"S2"}, geometry::Pose2{0, 0, 0}), unit("S2", {"S1"})};
  std::vector<std::string> lines;
  auto base_station = test::gaussian_base(
      cfg, *ep, clock, [&](auto, auto, std::string_view m) { lines.emplace_back(m); });
  REQUIRE(base_station->start().ok());
  REQUIRE(unit_ep->publish(meas("S1", "S2", 0, 2000, 0.0)).ok());
  auto far = meas("S1", "S2", std::uint64_t{1} << 63, 2000, 0.0);
  far.header.t = 10.0;
  REQUIRE(unit_ep->publish(far).ok());
  REQUIRE(unit_ep->publish(meas("S1", "S2", 0, 2000, 0.0, ~std::uint64_t{0})).ok());
  REQUIRE(unit_ep->publish(meas("S1", "S2", 1, 2000, 0.0)).ok());
  ep->poll(0ms);
  CHECK(base_station->stats().implausible == 2);
  CHECK(base_station->stats().accepted == 2);
  CHECK(base_station->stats().duplicates == 0);
  CHECK(base_station->window().size() == 2);
  const auto n = std::count_if(lines.begin(), lines.end(), [](const std::string& l) {
    return l.find("S1: dropped a measurement with an implausible sequence number") == 0;
  });
  CHECK(n == 2);
}

TEST_CASE(
    "a non-finite pose from the estimator is not published: counted, logged, the last "
    "good pose sent again flagged stale, the other units unharmed") {
  hal::ManualClock clock(hal::TimePoint{std::chrono::seconds{10}});
  auto bus = transport::InProcessBus::create();
  auto ep = bus->connect("base");
  auto unit_ep = bus->connect("S1");
  std::vector<transport::PoseEstimate> poses;
  REQUIRE(unit_ep
              ->subscribe(transport::MessageKind::pose, "",
                          [&](const transport::Message& m) {
                            poses.push_back(std::get<transport::PoseEstimate>(m));
                          })
              .ok());
  base::BaseConfig cfg;
  cfg.units = {unit("S1", {"S2"}, geometry::Pose2{0, 0, 0}), unit("S2", {"S1"})};
  auto est = plugin_host::Estimator::open("test_nonfinite", "{}", {SWARMLOC_TEST_PLUGIN_DIR});
  REQUIRE(est.ok());
  std::vector<std::string> lines;
  base::BaseStation b(cfg, std::move(est).value(), *ep, clock,
                      [&](auto, auto, std::string_view m) { lines.emplace_back(m); });
  REQUIRE(b.start().ok());
  REQUIRE(b.solve_now().ok());  // S1 known; S2 at (100, 200, 0.5)
  clock.advance(1s);
  REQUIRE(b.solve_now().ok());  // S2 NaN from now on
  REQUIRE(b.solve_now().ok());
  bus->release_due();
  unit_ep->poll(0ms);
  CHECK(b.stats().non_finite == 2);
  std::vector<transport::PoseEstimate> s1, s2;
  for (const auto& p : poses) (p.header.unit == "S1" ? s1 : s2).push_back(p);
  CHECK(s1.size() == 3);  // the other unit: every solve
  REQUIRE(s2.size() == 3);
  CHECK_FALSE(s2[0].stale);
  for (std::size_t k = 1; k < 3; ++k) {
    CHECK(s2[k].stale);
    CHECK(s2[k].x == 100.0);
    CHECK(s2[k].header.t == s2[0].header.t);  // its own time: 1 s old, not now
    CHECK(s2[k].header.seq > s2[k - 1].header.seq);
  }
  CHECK(std::count_if(lines.begin(), lines.end(), [](const std::string& l) {
          return l.find("a non-finite pose for S2 was not published") != std::string::npos;
        }) == 2);
  auto decoded = transport::decode(transport::encode(transport::Message{s2[1]}).value());
  REQUIRE(decoded.ok());
  CHECK(std::get<transport::PoseEstimate>(*decoded).stale);
}

TEST_CASE(
    "a measurement stamped in the future is dropped and counted, and cannot stop the window "
    "from ageing") {
  hal::ManualClock clock(hal::TimePoint{std::chrono::seconds{10}});
  auto bus = transport::InProcessBus::create();
  auto ep = bus->connect("base");
  auto unit_ep = bus->connect("S1");
  base::BaseConfig cfg;
  cfg.window_s = 5;
  cfg.units = {unit("S1", {"S2"}, geometry::Pose2{0, 0, 0}), unit("S2", {"S1"})};
  auto b = test::gaussian_base(cfg, *ep, clock);
  REQUIRE(b->start().ok());
  REQUIRE(unit_ep->publish(meas("S1", "S2", 250, 2000, 0.0)).ok());  // t = 35 s: 25 s ahead
  REQUIRE(unit_ep->publish(meas("S1", "S2", 0, 2000, 0.0)).ok());    // t = 10 s: now
  REQUIRE(unit_ep->publish(meas("S1", "S2", 5, 2000, 0.0)).ok());    // t = 10.5 s
  ep->poll(0ms);
  CHECK(b->stats().future == 1);
  CHECK(b->window().size() == 2);
  clock.advance(6s);  // now 16 s: both are older than window_s
  REQUIRE(unit_ep->publish(meas("S1", "S2", 1, 2000, 0.0)).ok());  // t = 10.1 s on arrival at 16
  ep->poll(0ms);
  CHECK(b->stats().too_old == 1);
  (void)b->solve_now();
  CHECK(b->window().empty());
  CHECK(b->stats().window_evicted == 2);
}

// Regressions found by fuzz/fuzz_base_config.cpp (inputs kept in fuzz/corpus/base_config/):
// both used to throw out of parse_base_config and terminate `swarmloc base`.
TEST_CASE(
    "base config: estimator params that are not UTF-8 are an error naming the file, not a crash") {
  const std::string yaml =
      "estimator:\n  plugin: gaussian\n  params: {refine\x92\xa0: true}\nunits: [{id: S1, known: "
      "true, pose: [0, 0, 0]}]\n";
  auto r = base::parse_base_config(yaml, "base.yaml");
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == hal::ErrorKind::invalid_argument);
  CHECK_THAT(r.error().message,
             Catch::StartsWith("base.yaml:3: estimator: params must be UTF-8 text"));
}

TEST_CASE(
    "base config: a mapping used as a key is an error naming the file and line, not a crash") {
  auto r = base::parse_base_config("units: [{id: S1}]\n? {a: 1}\n: 2\n", "base.yaml");
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().message ==
        "base.yaml:2: (top level): a key must be a plain word, not a list or a map");
}

// ---- pointing hints: where each assigned target should be, seen from the unit ----------------

namespace {

base::HintNode node(double x, double y, double phi, bool heading, double var_xy = 0,
                    double var_phi = 0, double age = 0) {
  base::HintNode n;
  n.x_mm = x;
  n.y_mm = y;
  n.phi_rad = phi;
  n.has_heading = heading;
  n.cov = Eigen::Vector3d(var_xy, var_xy, var_phi).asDiagonal();
  n.age_s = age;
  return n;
}

}  // namespace

TEST_CASE("pointing hint: the bearing is the target's direction in the unit's body frame") {
  constexpr double pi = std::numbers::pi;
  // Unit at the origin facing +y; a target at (1000, 0) is to its right: -pi/2.
  auto h = base::pointing_hint(node(0, 0, pi / 2, true), node(1000, 0, 0, false), 150);
  REQUIRE(h);
  CHECK(h->bearing == Approx(-pi / 2).margin(1e-12));
  CHECK(h->sigma == Approx(2 * pi / 4096));  // exact poses: one encoder step, never 0
  // Behind it: +-pi, always inside [-pi, pi).
  h = base::pointing_hint(node(0, 0, 0, true), node(-2000, 0, 0, false), 150);
  REQUIRE(h);
  CHECK(std::abs(h->bearing) == Approx(pi));
  CHECK(h->bearing < pi);
  h = base::pointing_hint(node(500, 500, -pi / 4, true), node(1500, 1500, 0, false), 150);
  REQUIRE(h);
  CHECK(h->bearing == Approx(pi / 2));
}

TEST_CASE(
    "pointing hint: sigma from the positions across the line of sight, the heading and the age") {
  constexpr double pi = std::numbers::pi;
  // Target 100 mm (1σ) uncertain at 1000 mm: 0.1 rad. Only the across component counts:
  // the same uncertainty along the line of sight alone changes nothing.
  auto h = base::pointing_hint(node(0, 0, 0, true), node(1000, 0, 0, false, 100 * 100), 0);
  REQUIRE(h);
  CHECK(h->sigma == Approx(0.1));
  base::HintNode along = node(1000, 0, 0, false);
  along.cov(0, 0) = 300 * 300;
  CHECK(base::pointing_hint(node(0, 0, 0, true), along, 0)->sigma == Approx(2 * pi / 4096));
  // The unit's own position counts the same way, its heading one for one.
  h = base::pointing_hint(node(0, 0, 0, true, 100 * 100, 0.05 * 0.05),
                          node(1000, 0, 0, false, 100 * 100), 0);
  REQUIRE(h);
  CHECK(h->sigma == Approx(std::sqrt(0.01 + 0.01 + 0.0025)));
  // An estimate 2 s old of robots driving up to 150 mm/s: 300 mm across at each end.
  h = base::pointing_hint(node(0, 0, 0, true, 0, 0, 2.0), node(3000, 0, 0, false, 0, 0, 2.0), 150);
  REQUIRE(h);
  CHECK(h->sigma == Approx(std::sqrt(2.0) * 300 / 3000));
}

TEST_CASE(
    "pointing hint: left out without the unit's heading, at zero distance, or when too vague to "
    "help") {
  CHECK_FALSE(base::pointing_hint(node(0, 0, 0, false), node(1000, 0, 0, false), 150));
  CHECK_FALSE(base::pointing_hint(node(0, 0, 0, true), node(0, 0, 0, false), 150));
  // 800 mm across at 600 mm: no better than a blind search.
  CHECK_FALSE(base::pointing_hint(node(0, 0, 0, true), node(600, 0, 0, false, 800 * 800), 150));
  CHECK_FALSE(base::pointing_hint(node(0, 0, 0, true, 0, 0, 30.0), node(2000, 0, 0, false), 150));
}

TEST_CASE("the base attaches a pointing hint to each assigned slot whose geometry it knows") {
  constexpr double pi = std::numbers::pi;
  hal::ManualClock clock;
  auto bus = transport::InProcessBus::create();
  auto ep = bus->connect("base");
  auto unit_ep = bus->connect("S1");
  base::BaseConfig cfg;
  cfg.assignment.enabled = true;
  cfg.assignment.targets_per_unit = 2;
  // S1 known at the origin facing +y, S2 known at (1000, 0); S3 not placed yet.
  cfg.units = {unit("S1", {"S2", "S3"}, geometry::Pose2{0, 0, pi / 2}),
               unit("S2", {"S1"}, geometry::Pose2{1000, 0, pi}), unit("S3", {"S1"})};
  auto base_station = test::gaussian_base(cfg, *ep, clock);
  base::BaseStation& b = *base_station;
  std::vector<transport::Schedule> schedules;
  test::record_schedules(*unit_ep, "S1", schedules);
  REQUIRE(b.start().ok());
  (void)b.step();
  unit_ep->poll(0ms);
  REQUIRE_FALSE(schedules.empty());
  int to_s2 = 0, to_s3 = 0;
  for (const auto& s : schedules.back().slots) {
    if (s.target == "S2") {
      ++to_s2;
      REQUIRE(s.hint);
      CHECK(s.hint->bearing == Approx(-pi / 2));
    } else if (s.target == "S3") {
      ++to_s3;
      CHECK_FALSE(s.hint);  // nothing known of S3: its search stays blind
    }
  }
  CHECK(to_s2 > 0);
  CHECK(to_s3 > 0);
  CHECK(b.stats().hints_sent >= 1);
  CHECK(b.stats().hints_withheld >= 1);
  // S1 -> S3: no position of S3; S3 -> S1: no heading of S3 (S2 -> S1 has its hint).
  CHECK(b.stats().hints_withheld == 2);
  CHECK(b.stats().hints_no_target == 1);
  CHECK(b.stats().hints_no_heading == 1);
  CHECK(b.stats().hints_too_vague == 0);
  CHECK(b.stats().hints_sent == 2);
}

TEST_CASE("made-up target ids become landmarks only up to max_new_landmarks at a time") {
  hal::ManualClock clock(hal::TimePoint{std::chrono::seconds{10}});
  auto bus = transport::InProcessBus::create();
  auto ep = bus->connect("base");
  auto unit_ep = bus->connect("S1");
  base::BaseConfig cfg;
  cfg.window_s = 5;
  cfg.max_new_landmarks = 3;
  cfg.landmarks = {"L1"};
  cfg.units = {unit("S1", {"S2"}, geometry::Pose2{0, 0, 0}), unit("S2", {"S1"})};
  std::vector<std::string> lines;
  auto b = test::gaussian_base(cfg, *ep, clock,
                               [&](auto, auto, std::string_view m) { lines.emplace_back(m); });
  REQUIRE(b->start().ok());
  std::uint64_t seq = 0;
  auto send = [&](const std::string& target) {
    auto m = meas("S1", target, seq++, 2000, 0.0);
    m.header.t = 10.0;
    REQUIRE(unit_ep->publish(m).ok());
  };
  send("S2");                                                   // a unit
  send("L1");                                                   // a config landmark
  for (int i = 0; i < 500; ++i) send("X" + std::to_string(i));  // a flood of made-up ids
  send("X1");  // one already admitted: still accepted
  ep->poll(0ms);
  CHECK(b->stats().accepted == 2 + 3 + 1);
  CHECK(b->stats().unknown_target == 497);
  CHECK(b->last_problem().landmarks.size() <= 4);
  (void)b->solve_now();
  CHECK(b->last_problem().landmarks.size() == 4);  // L1 and X0..X2
  const auto n = std::count_if(lines.begin(), lines.end(), [](const std::string& l) {
    return l.find("dropped a measurement of 'X") != std::string::npos;
  });
  CHECK(n == 9);  // the 1st, 2nd, 4th, ... 256th: a flood cannot flood the log
  // Once the admitted ones leave the window, new ids are admitted again.
  clock.advance(6s);
  (void)b->solve_now();
  auto m = meas("S1", "Y1", seq++, 2000, 0.0);
  m.header.t = 16.0;
  REQUIRE(unit_ep->publish(m).ok());
  ep->poll(0ms);
  CHECK(b->stats().unknown_target == 497);
  CHECK(b->window().size() == 1);
}

TEST_CASE(
    "a full window evicts from the unit holding the most: one unit's flood costs the others "
    "nothing, and its loss is counted and logged") {
  hal::ManualClock clock(hal::TimePoint{std::chrono::seconds{10}});
  auto bus = transport::InProcessBus::create();
  auto ep = bus->connect("base");
  auto unit_ep = bus->connect("S1");
  base::BaseConfig cfg;
  cfg.max_measurements = 100;
  cfg.units = {unit("S1", {"S2"}, geometry::Pose2{0, 0, 0}), unit("S2", {"S1"}),
               unit("S3", {"S1"})};
  std::vector<std::string> lines;
  auto b = test::gaussian_base(cfg, *ep, clock,
                               [&](auto, auto, std::string_view m) { lines.emplace_back(m); });
  REQUIRE(b->start().ok());
  auto send = [&](const std::string& from, std::uint64_t seq) {
    auto m = meas(from, "S1", seq, 2000, 0.0);
    if (from == "S1") m.target = "S2";
    m.header.t = 10.0;
    REQUIRE(unit_ep->publish(m).ok());
  };
  // S2 and S3 report 20 each, in turns with S1, which then floods: 1000 readings.
  for (std::uint64_t i = 0; i < 20; ++i) {
    send("S2", i);
    send("S3", i);
    send("S1", i);
  }
  for (std::uint64_t i = 20; i < 1000; ++i) send("S1", i);
  ep->poll(0ms);
  const auto window = b->window();
  auto held = [&](const std::string& u) {
    return std::count_if(window.begin(), window.end(),
                         [&](const transport::Measurement& m) { return m.header.unit == u; });
  };
  CHECK(window.size() == 100);
  CHECK(held("S2") == 20);  // oldest-first eviction had left S2 and S3 none
  CHECK(held("S3") == 20);
  CHECK(held("S1") == 60);
  CHECK(b->window_share("S1") == 60);
  // S1 kept its newest, in arrival order.
  std::vector<std::uint64_t> s1;
  for (const auto& m : window)
    if (m.header.unit == "S1") s1.push_back(m.header.seq);
  REQUIRE(s1.size() == 60);
  CHECK(s1.front() == 940);
  CHECK(std::adjacent_find(s1.begin(), s1.end(), [](auto a, auto c) { return c != a + 1; }) ==
        s1.end());
  CHECK(b->stats().window_full == 940);
  CHECK(b->stats().window_evicted == 940);
  CHECK(b->stats().window_full_by_unit.at("S1") == 940);
  CHECK(b->stats().window_full_by_unit.count("S2") == 0);
  const auto n = std::count_if(lines.begin(), lines.end(), [](const std::string& l) {
    return l.find("S1: the window is full (max_measurements 100): dropped this unit's oldest") == 0;
  });
  CHECK(n == 10);  // the 1st, 2nd, 4th, ... 512th
  // Two units filling the window alike share it equally, each losing its own oldest.
  clock.advance(1s);
  b->clear_window();
  for (std::uint64_t i = 0; i < 60; ++i) {
    send("S2", 20 + i);
    send("S3", 20 + i);
  }
  ep->poll(0ms);
  const auto even = b->window();
  REQUIRE(even.size() == 100);
  CHECK(even.front().header.seq == 20 + 10);
  CHECK(b->window_share("S2") == 50);
  CHECK(b->window_share("S3") == 50);
}

TEST_CASE(
    "two processes with one unit id: the base warns naming the unit once their epochs keep "
    "alternating, and counts it, a restart stays quiet") {
  hal::ManualClock clock(hal::TimePoint{std::chrono::seconds{10}});
  auto bus = transport::InProcessBus::create();
  auto ep = bus->connect("base");
  auto unit_ep = bus->connect("S1");
  base::BaseConfig cfg;
  cfg.units = {unit("S1", {"S2"}, geometry::Pose2{0, 0, 0}), unit("S2", {"S1"})};
  std::vector<std::string> lines;
  auto b = test::gaussian_base(cfg, *ep, clock,
                               [&](auto, auto, std::string_view m) { lines.emplace_back(m); });
  REQUIRE(b->start().ok());
  auto send = [&](const std::string& from, std::uint64_t seq, std::uint64_t epoch) {
    auto m = meas(from, from == "S1" ? "S2" : "S1", seq, 2000, 0.0, epoch);
    m.header.t = 10.0;
    REQUIRE(unit_ep->publish(m).ok());
  };
  // S1 restarts: run 1, run 2, one straggler of run 1.
  send("S1", 0, 1);
  send("S1", 0, 2);
  send("S1", 1, 1);
  send("S1", 1, 2);
  // S2 runs twice at once: runs 100 and 200 alternate.
  for (std::uint64_t i = 0; i < 10; ++i) {
    send("S2", i, 100);
    send("S2", i, 200);
  }
  ep->poll(0ms);
  CHECK(b->stats().interleaved == 1 + 9);
  CHECK(b->sequences().stats("S2", transport::MessageKind::measurement).interleaved == 9);
  std::vector<std::string> warned;
  std::copy_if(lines.begin(), lines.end(), std::back_inserter(warned),
               [](const std::string& l) { return l.find("two runs of this unit") != l.npos; });
  REQUIRE(warned.size() == 2);  // the 4th and the 8th
  CHECK(warned[0] ==
        "S2: two runs of this unit send at once (epoch 100 keeps arriving between those of the "
        "newer epoch 200, 4 times): two processes run as unit S2? Only the newer run's "
        "measurements are used; stop one");
  CHECK(b->stats().accepted == 3 + 11);  // S1: 1:0, 2:0, 2:1; S2: 100:0 and run 200
}
