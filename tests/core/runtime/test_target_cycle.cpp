// The target cycle on its own: which target is visited, how a visit goes from search to
// measure, and how the base's assignment reshapes the cycle.
#include <catch2/catch.hpp>

#include "swarmloc/runtime/target_cycle.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;
using runtime::TargetCycle;
using runtime::TargetPhase;

namespace {

const hal::TimePoint t0 = hal::TimePoint{} + 100s;

TargetCycle cycle_of(std::vector<std::string> ids, int lock_frames = 3, int k = 2,
                     double timeout_s = 10.0) {
  TargetCycle c(std::move(ids), runtime::VisitRules{lock_frames, k, timeout_s});
  c.restart(0, t0);
  return c;
}

std::vector<transport::ScheduleSlot> naming(std::vector<std::string> targets) {
  std::vector<transport::ScheduleSlot> slots;
  double t = 0;
  for (auto& id : targets) {
    slots.push_back({id, t, t + 0.5});
    t += 0.5;
  }
  return slots;
}

}  // namespace

TEST_CASE(
    "target cycle: a visit searches, acquires, then measures after lock_frames centred frames in a "
    "row") {
  auto c = cycle_of({"A", "B"}, 3);
  CHECK(c.phase() == TargetPhase::search);
  CHECK_FALSE(c.observe(true, false, true));
  CHECK(c.phase() == TargetPhase::acquire);
  CHECK_FALSE(c.observe(true, false, false));  // off centre: the count starts again
  CHECK_FALSE(c.observe(true, false, true));
  CHECK_FALSE(c.observe(true, false, true));
  CHECK(c.phase() == TargetPhase::acquire);
  CHECK(c.observe(true, false, true));
  CHECK(c.phase() == TargetPhase::measure);
  CHECK(c.observe(true, false, true));  // every locked frame is measured
  CHECK_FALSE(c.observe(true, false, false));
  CHECK(c.phase() == TargetPhase::acquire);  // off centre while measuring
}

TEST_CASE("target cycle: a lost target keeps its phase until the controller sweeps again") {
  auto c = cycle_of({"A"}, 1);
  CHECK(c.observe(true, false, true));
  CHECK_FALSE(c.observe(false, false, false));
  CHECK(c.phase() == TargetPhase::measure);
  CHECK_FALSE(c.observe(false, true, false));
  CHECK(c.phase() == TargetPhase::search);
}

TEST_CASE("target cycle: K readings end a visit, a restart starts the count again") {
  auto c = cycle_of({"A", "B"}, 1, 2);
  CHECK_FALSE(c.reading_published());
  CHECK(c.reading_published());
  CHECK(c.readings() == 2);
  c.restart(c.next_in_cycle(), t0);
  CHECK(c.target_id() == "B");
  CHECK(c.readings() == 0);
  CHECK(c.phase() == TargetPhase::search);
  CHECK(c.next_in_cycle() == 0);  // wraps
}

TEST_CASE("target cycle: a visit times out only after its timeout has passed") {
  auto c = cycle_of({"A"}, 3, 2, 10.0);
  CHECK_FALSE(c.timed_out(t0 + 10s));
  CHECK(c.timed_out(t0 + 10s + 1ms));
  c.restart(0, t0 + 10s);
  CHECK_FALSE(c.timed_out(t0 + 15s));
}

TEST_CASE(
    "target cycle: restart takes the index modulo the targets and one outside the cycle starts at "
    "its first") {
  auto c = cycle_of({"A", "B", "C"});
  c.restart(4, t0);
  CHECK(c.target_id() == "B");
  REQUIRE(c.assign(naming({"C", "A"})).visit_ended);
  c.restart(1, t0);  // B is not in the cycle
  CHECK(c.target_id() == "C");
}

TEST_CASE(
    "target cycle: the schedule's named targets become the cycle in the order named, a re-ranking "
    "changes nothing") {
  auto c = cycle_of({"A", "B", "C"});
  auto a = c.assign(naming({"C", "A", "C"}));
  CHECK(a.changed);
  CHECK_FALSE(a.visit_ended);  // A is still named: its visit goes on
  CHECK(c.active_ids() == std::vector<std::string>{"C", "A"});
  CHECK(c.target_id() == "A");
  CHECK(c.next_in_cycle() == 2);  // C, after A in the new order
  a = c.assign(naming({"A", "C"}));
  CHECK_FALSE(a.changed);
  CHECK(c.active_ids() == std::vector<std::string>{"C", "A"});
}

TEST_CASE(
    "target cycle: unknown names are flagged and a schedule naming none it knows is every target") {
  auto c = cycle_of({"A", "B"});
  auto a = c.assign(naming({"Z"}));
  CHECK(a.unknown);
  CHECK_FALSE(a.changed);  // every target, as before
  a = c.assign(naming({"B"}));
  CHECK(a.changed);
  CHECK(a.visit_ended);  // A is no longer named
  a = c.assign({{"", 0.0, 1.0}});
  CHECK(a.changed);
  CHECK(c.active_ids() == std::vector<std::string>{"A", "B"});
}

TEST_CASE("target cycle: a visit is hinted at most once, a new visit not yet") {
  auto c = cycle_of({"A"});
  CHECK_FALSE(c.hinted());
  c.mark_hinted();
  CHECK(c.hinted());
  c.restart(0, t0);
  CHECK_FALSE(c.hinted());
}
