#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "base_rig.hpp"
#include "swarmloc/base/assignment.hpp"
#include "swarmloc/base/base_station.hpp"
#include "swarmloc/transport/in_process.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;

namespace {

base::NodeState placed(std::string id, double x, double y, double sigma = 0, bool known = false) {
  base::NodeState n;
  n.id = std::move(id);
  n.known = known;
  n.has_position = n.has_heading = true;
  n.x_mm = x;
  n.y_mm = y;
  n.sigma_mm = sigma;
  return n;
}

base::NodeState unplaced(std::string id) {
  base::NodeState n;
  n.id = std::move(id);
  return n;
}

base::AssignmentConfig assignment_config(int k) {
  base::AssignmentConfig c;
  c.enabled = true;
  c.targets_per_unit = k;
  return c;
}

}  // namespace

TEST_CASE(
    "assignment: a unit gets the targets in range its readings are worth most to: the uncertain, "
    "then anchors and near ones") {
  // U1 at the origin, known to 50 mm; A1 an anchor 3 m away, U2 1 m away but uncertain by
  // 400 mm (U1's reading places it: worth most), U3 at 2 m and well known (a reading of it
  // is nearly as good as one of A1), U4 beyond the 8 m working range.
  const std::vector<base::NodeState> nodes{placed("U1", 0, 0, 50), placed("A1", 3000, 0, 0, true),
                                           placed("U2", 0, 1000, 400), placed("U3", 0, -2000, 10),
                                           placed("U4", 9000, 0, 0, true)};
  auto lists = base::assign_targets({{"U1", {}, {}}}, nodes, assignment_config(3));
  REQUIRE(lists.size() == 1);
  CHECK(lists[0] == std::vector<std::string>{"U2", "A1", "U3"});
  // With two slots U3 still gets one: nobody else measures it (the coverage pass).
  lists = base::assign_targets({{"U1", {}, {}}}, nodes, assignment_config(2));
  CHECK(lists[0] == std::vector<std::string>{"U2", "U3"});
  // An anchor ranging an anchor learns nothing: A1 is given the estimated units only, the most
  // uncertain first, and never U4.
  lists = base::assign_targets({{"A1", {}, {}}}, nodes, assignment_config(4));
  CHECK(lists[0] == std::vector<std::string>{"U2", "U1", "U3"});
}

TEST_CASE(
    "assignment: a unit without a heading is sent to a far anchor (a bearing fixes a heading "
    "better far away)") {
  base::NodeState u = placed("U1", 0, 0, 30);
  u.has_heading = false;
  const std::vector<base::NodeState> nodes{u, placed("A1", 1000, 0, 0, true),
                                           placed("A2", 0, 6000, 0, true)};
  CHECK(base::assign_targets({{"U1", {}, {}}}, nodes, assignment_config(1))[0] ==
        std::vector<std::string>{"A2"});
  // With a heading, the near anchor pins its position better.
  const std::vector<base::NodeState> full{placed("U1", 0, 0, 30), nodes[1], nodes[2]};
  CHECK(base::assign_targets({{"U1", {}, {}}}, full, assignment_config(1))[0] ==
        std::vector<std::string>{"A1"});
}

TEST_CASE("assignment: only candidates the unit can detect, none nearer than the LiDAR's 0.5 m") {
  const std::vector<base::NodeState> nodes{placed("U1", 0, 0), placed("A1", 300, 0, 0, true),
                                           placed("A2", 2000, 0, 0, true),
                                           placed("A3", 0, 2500, 0, true)};
  const auto lists = base::assign_targets({{"U1", {"A1", "A3"}, {}}}, nodes, assignment_config(3));
  CHECK(lists[0] == std::vector<std::string>{"A3"});
}

TEST_CASE("assignment: a landmark on the sight line blocks it") {
  CHECK(base::sight_blocked(0, 0, 4000, 0, 2000, 100, 150));
  CHECK_FALSE(base::sight_blocked(0, 0, 4000, 0, 2000, 200, 150));
  CHECK_FALSE(base::sight_blocked(0, 0, 4000, 0, 4100, 0, 150));  // behind the target
  const std::vector<base::NodeState> nodes{placed("U1", 0, 0), placed("A1", 4000, 0, 0, true),
                                           placed("U2", 2000, 50, 500),
                                           placed("A2", 0, 5000, 0, true)};
  const auto lists = base::assign_targets({{"U1", {"A1", "A2"}, {}}}, nodes, assignment_config(2));
  CHECK(lists[0] == std::vector<std::string>{"A2"});
}

TEST_CASE("assignment: a current target is kept over a slightly better newcomer (hysteresis)") {
  const std::vector<base::NodeState> nodes{placed("U1", 0, 0), placed("A1", 4000, 0, 0, true),
                                           placed("A2", 0, 3800, 0, true)};
  CHECK(base::assign_targets({{"U1", {}, {}}}, nodes, assignment_config(1))[0] ==
        std::vector<std::string>{"A2"});
  CHECK(base::assign_targets({{"U1", {}, {"A1"}}}, nodes, assignment_config(1))[0] ==
        std::vector<std::string>{"A1"});
  // ... but not over a much better one.
  const std::vector<base::NodeState> closer{placed("U1", 0, 0), placed("A1", 7000, 0, 0, true),
                                            placed("A2", 0, 1000, 0, true)};
  CHECK(base::assign_targets({{"U1", {}, {"A1"}}}, closer, assignment_config(1))[0] ==
        std::vector<std::string>{"A2"});
}

TEST_CASE(
    "assignment: a unit the base cannot place ranges its searcher, then the placed nodes of its "
    "plan") {
  // Nothing placed that it lists: it keeps its plan.
  const std::vector<base::NodeState> none{unplaced("U1"), unplaced("U2")};
  CHECK(base::assign_targets({{"U1", {"U2"}, {"U2"}}}, none, assignment_config(3))[0] ==
        std::vector<std::string>{"U2"});
  // A1 is handed U1 to search for; U1 ranges A1 back (the mutual pair that places it with its
  // heading), then the placed nodes of its plan (A2), never the unplaced U2 it cannot use.
  const std::vector<base::NodeState> nodes{unplaced("U1"), unplaced("U2"),
                                           placed("A1", 4000, 0, 0, true),
                                           placed("A2", 0, 4000, 0, true)};
  const std::vector<base::AssignedUnit> units{
      {"U1", {"U2", "A2", "A1"}, {"U2", "A2"}}, {"A1", {"U1"}, {}}, {"A2", {}, {}}};
  const auto lists = base::assign_targets(units, nodes, assignment_config(3));
  CHECK(lists[1] == std::vector<std::string>{"U1"});
  CHECK(lists[0] == std::vector<std::string>{"A1", "A2"});
  CHECK(lists[2] == std::vector<std::string>{"U2"});  // A2 searches for the other one
}

TEST_CASE(
    "assignment: an estimated unit nobody measures is given to the best-placed unit with a full "
    "pose") {
  // U1 and U2 both prefer the anchors; U3 is measured by nobody, so the one nearer to it
  // (U2) gives up its worst choice for it.
  // U1 and U2 are uncertain themselves (500 mm), so the anchors are worth more to them than
  // the well-known U3 (30 mm).
  const std::vector<base::NodeState> nodes{
      placed("A1", 0, 0, 0, true), placed("A2", 1000, 0, 0, true), placed("U1", 0, 1000, 500),
      placed("U2", 1000, 1000, 500), placed("U3", 3000, 1000, 30)};
  const std::vector<base::AssignedUnit> units{{"U1", {"A1", "A2"}, {}},
                                              {"U2", {"A1", "A2", "U3"}, {}}};
  const auto lists = base::assign_targets(units, nodes, assignment_config(2));
  CHECK(lists[0] == std::vector<std::string>{"A1", "A2"});
  CHECK(lists[1] == std::vector<std::string>{"A2", "U3"});
}

TEST_CASE("assignment config: bad values name the key") {
  auto c = assignment_config(0);
  auto s = c.validate("base.yaml");
  REQUIRE_FALSE(s.ok());
  CHECK_THAT(s.error().message, Catch::Contains("base.yaml: assignment.targets_per_unit"));
  auto r = base::parse_base_config("assignment: {period: 5}\nunits: [{id: S1}]\n", "base.yaml");
  REQUIRE_FALSE(r.ok());
  CHECK_THAT(r.error().message, Catch::Contains("base.yaml:1: assignment.period: unknown key"));
  auto r2 =
      base::parse_base_config("assignment: {max_range_mm: 100}\nunits: [{id: S1}]\n", "base.yaml");
  REQUIRE_FALSE(r2.ok());
  CHECK_THAT(r2.error().message,
             Catch::Contains("assignment.max_range_mm: must exceed min_range_mm"));
  auto ok = base::parse_base_config(
      "assignment: {targets_per_unit: 2, period_s: 3}\nunits: [{id: S1}]\n", "base.yaml");
  REQUIRE(ok.ok());
  CHECK(ok->assignment.enabled);
  CHECK(ok->assignment.targets_per_unit == 2);
  CHECK(ok->assignment.period_s == Approx(3));
}

TEST_CASE(
    "the base's assignment rides on the schedule: slots name the targets, and follow the "
    "estimates") {
  hal::ManualClock clock;
  auto bus = transport::InProcessBus::create();
  auto ep = bus->connect("base");
  auto unit_ep = bus->connect("U1");
  auto a2_ep = bus->connect("A2");
  base::BaseConfig cfg;
  cfg.assignment = assignment_config(1);
  cfg.assignment.period_s = 2.0;
  auto anchor = [](std::string id, double x, double y) {
    base::BaseUnit u;
    u.id = std::move(id);
    u.pose = geometry::PoseGaussian{geometry::Pose2{x, y, 0}, Eigen::Matrix3d::Zero()};
    return u;
  };
  base::BaseUnit u1;
  u1.id = "U1";
  u1.targets = {"A1", "A2"};  // the plan until the base has an estimate: A1
  cfg.units = {anchor("A1", -4000, 0), anchor("A2", 6000, 0), u1};
  auto base_station = test::gaussian_base(cfg, *ep, clock);
  base::BaseStation& b = *base_station;
  std::vector<transport::Schedule> schedules;
  test::record_schedules(*unit_ep, "U1", schedules);
  REQUIRE(b.start().ok());
  (void)b.step();
  unit_ep->poll(0ms);
  REQUIRE_FALSE(schedules.empty());
  for (const auto& s : schedules.back().slots) CHECK(s.target == "A1");
  // A2 sees U1 1 m behind it, at (5000, 0): the base places U1 there, and its next round
  // swaps A1, 9 m away (beyond the 8 m working range), for the anchor at 1 m.
  for (std::uint64_t i = 0; i < 5; ++i) {
    transport::Measurement m;
    m.header = {"A2", 1, i, 1.0 + 0.1 * static_cast<double>(i)};
    m.target = "U1";
    m.rho = 1000;
    m.theta = -std::numbers::pi;
    m.sigma_rho = 20;
    m.sigma_theta = 0.002;
    REQUIRE(a2_ep->publish(m).ok());
  }
  for (int i = 0; i < 40; ++i) {
    clock.advance(100ms);
    (void)b.step();
  }
  unit_ep->poll(0ms);
  REQUIRE(b.assignment().at("U1") == std::vector<std::string>{"A2"});
  CHECK(b.stats().retargets >= 1);
  for (const auto& s : schedules.back().slots) CHECK(s.target == "A2");
}

TEST_CASE(
    "assignment: a unit nobody can place is handed to an anchor to search for, one per searcher, "
    "until found") {
  const std::vector<base::NodeState> nodes{
      placed("A1", 0, 0, 0, true), placed("A2", 3000, 0, 0, true), placed("U1", 1500, 1500, 30),
      unplaced("U2"), unplaced("U3")};
  const std::vector<base::AssignedUnit> units{{"A1", {}, {}}, {"A2", {}, {}}, {"U1", {}, {}}};
  auto lists = base::assign_targets(units, nodes, assignment_config(2));
  // Each anchor searches for one of them; U1 (estimated, not exact) is not needed.
  CHECK(lists[0].back() == "U2");
  CHECK(lists[1].back() == "U3");
  CHECK(std::count(lists[2].begin(), lists[2].end(), "U2") +
            std::count(lists[2].begin(), lists[2].end(), "U3") ==
        0);
  // Next round: the searches go on (no churn between the two).
  const std::vector<base::AssignedUnit> again{
      {"A1", {}, lists[0]}, {"A2", {}, lists[1]}, {"U1", {}, lists[2]}};
  lists = base::assign_targets(again, nodes, assignment_config(2));
  CHECK(lists[0].back() == "U2");
  CHECK(lists[1].back() == "U3");
}

TEST_CASE(
    "assignment: a unit whose estimate aged past lost_sigma_mm is searched for like an unplaced "
    "one") {
  // U1's last estimate puts it 9 m from A1 (beyond the working range), but it is 2.5 m
  // uncertain: it is lost, and A1 is sent to find it by a sweep.
  const std::vector<base::NodeState> nodes{placed("A1", 0, 0, 0, true),
                                           placed("U1", 9000, 0, 2500)};
  const std::vector<base::AssignedUnit> units{{"A1", {}, {}}, {"U1", {}, {}}};
  auto lists = base::assign_targets(units, nodes, assignment_config(2));
  CHECK(lists[0] == std::vector<std::string>{"U1"});
  CHECK(lists[1] == std::vector<std::string>{"A1"});  // and U1 ranges its searcher back
  // Known to 1.5 m it is still placed: out of range, nobody is sent.
  const std::vector<base::NodeState> placed_nodes{nodes[0], placed("U1", 9000, 0, 1500)};
  lists = base::assign_targets(units, placed_nodes, assignment_config(2));
  CHECK(lists[0].empty());
  auto c = assignment_config(2);
  c.lost_sigma_mm = 0;
  CHECK_THAT(c.validate("base.yaml").error().message,
             Catch::Contains("assignment.lost_sigma_mm: must be > 0"));
  auto ok = base::parse_base_config("assignment: {lost_sigma_mm: 3000}\nunits: [{id: S1}]\n",
                                    "base.yaml");
  REQUIRE(ok.ok());
  CHECK(ok->assignment.lost_sigma_mm == Approx(3000));
}

TEST_CASE(
    "assignment: an unplaced unit is searched for by a unit it ranged lately (it is in its range "
    "and sight)") {
  base::NodeState u1 = unplaced("U1");
  u1.ranged = {"A2", "A1"};  // newest first: it ranged A2 last
  const std::vector<base::NodeState> nodes{placed("A1", 0, 0, 0, true),
                                           placed("A2", 8000, 0, 0, true), u1};
  const std::vector<base::AssignedUnit> units{{"A1", {}, {}}, {"A2", {}, {}}, {"U1", {}, {}}};
  auto lists = base::assign_targets(units, nodes, assignment_config(2));
  CHECK(lists[1] == std::vector<std::string>{"U1"});  // A2, not the first anchor
  CHECK(lists[0].empty());
  CHECK(lists[2].front() == "A2");  // and U1 ranges A2 back
  // Without such a reading the first anchor that lists it searches.
  const std::vector<base::NodeState> blind{nodes[0], nodes[1], unplaced("U1")};
  lists = base::assign_targets(units, blind, assignment_config(2));
  CHECK(lists[0] == std::vector<std::string>{"U1"});
  CHECK(lists[1].empty());
}
