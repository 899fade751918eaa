#include <catch2/catch.hpp>

#include "swarmloc/transport/sequence.hpp"

using namespace swarmloc::transport;

namespace {
Header h(std::uint64_t seq, std::uint64_t epoch = 1, const char* unit = "S1") {
  return Header{unit, epoch, seq, 0.0};
}
}  // namespace

TEST_CASE("in-order stream has no gaps and no duplicates") {
  SequenceTracker t;
  for (std::uint64_t i = 0; i < 10; ++i)
    CHECK(t.observe(MessageKind::measurement, h(i)) == Arrival::fresh);
  const auto s = t.stats("S1", MessageKind::measurement);
  CHECK(s.accepted == 10);
  CHECK(s.missing == 0);
  CHECK(s.duplicates == 0);
}

TEST_CASE("a resent message is a duplicate, a skipped number a gap that a late arrival fills") {
  SequenceTracker t;
  CHECK(t.observe(MessageKind::measurement, h(0)) == Arrival::fresh);
  CHECK(t.observe(MessageKind::measurement, h(3)) == Arrival::fresh);
  CHECK(t.stats("S1", MessageKind::measurement).missing == 2);
  CHECK(t.observe(MessageKind::measurement, h(3)) == Arrival::duplicate);
  CHECK(t.observe(MessageKind::measurement, h(1)) == Arrival::late);
  CHECK(t.observe(MessageKind::measurement, h(1)) == Arrival::duplicate);
  const auto s = t.stats("S1", MessageKind::measurement);
  CHECK(s.accepted == 3);
  CHECK(s.late == 1);
  CHECK(s.duplicates == 2);
  CHECK(s.missing == 1);  // seq 2 never came
}

TEST_CASE("streams are per unit and per kind") {
  SequenceTracker t;
  CHECK(t.observe(MessageKind::measurement, h(0, 1, "S1")) == Arrival::fresh);
  CHECK(t.observe(MessageKind::measurement, h(0, 1, "S2")) == Arrival::fresh);
  CHECK(t.observe(MessageKind::pose, h(0, 1, "S1")) == Arrival::fresh);
  CHECK(t.totals().accepted == 3);
  CHECK(t.totals().duplicates == 0);
}

TEST_CASE("a restarted sender (new epoch) starts over, the old epoch's stragglers are stale") {
  SequenceTracker t;
  t.observe(MessageKind::measurement, h(0, 5));
  t.observe(MessageKind::measurement, h(2, 5));  // gap at 1
  CHECK(t.observe(MessageKind::measurement, h(0, 6)) == Arrival::fresh);
  auto s = t.stats("S1", MessageKind::measurement);
  CHECK(s.restarts == 1);
  CHECK(s.abandoned == 1);
  CHECK(s.missing == 0);
  CHECK(t.observe(MessageKind::measurement, h(1, 5)) == Arrival::stale_epoch);
  CHECK(t.stats("S1", MessageKind::measurement).stale == 1);
}

TEST_CASE("a forged huge sequence number cannot exhaust memory") {
  SequenceTracker t(100);
  t.observe(MessageKind::measurement, h(0));
  CHECK(t.observe(MessageKind::measurement, h(1'000'000'000'000ULL)) == Arrival::fresh);
  const auto s = t.stats("S1", MessageKind::measurement);
  CHECK(s.missing == 100);
  CHECK(s.abandoned == 1'000'000'000'000ULL - 1 - 100);
}
