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

TEST_CASE(
    "two senders with one id: every return to the older epoch after the newer one counts as "
    "interleaved, a restart's straggler once") {
  SequenceTracker t;
  // A restart: run 5 ends, run 6 starts, one of run 5's arrives late. Once, not more.
  t.observe(MessageKind::measurement, h(0, 5));
  t.observe(MessageKind::measurement, h(1, 5));
  t.observe(MessageKind::measurement, h(0, 6));
  CHECK(t.observe(MessageKind::measurement, h(2, 5)) == Arrival::stale_epoch);
  CHECK(t.observe(MessageKind::measurement, h(1, 6)) == Arrival::fresh);
  CHECK(t.stats("S1", MessageKind::measurement).interleaved == 1);
  // Two processes as S2: runs 8 and 9 alternate; run 8's back-to-back ones count once.
  for (std::uint64_t i = 0; i < 10; ++i) {
    t.observe(MessageKind::measurement, h(i, 8, "S2"));
    t.observe(MessageKind::measurement, h(i, 9, "S2"));
  }
  t.observe(MessageKind::measurement, h(10, 8, "S2"));
  t.observe(MessageKind::measurement, h(11, 8, "S2"));
  const auto s2 = t.stats("S2", MessageKind::measurement);
  CHECK(s2.interleaved == 10);  // run 8's 2nd to 11th, each after one of run 9; not its 12th
  CHECK(s2.stale == 11);
  CHECK(s2.restarts == 1);
  CHECK(t.totals().interleaved == 11);
}

TEST_CASE("a jump further than the window abandons what falls out of it, keeps the rest open") {
  SequenceRules r;
  r.window = 128;
  SequenceTracker t(r);
  t.observe(MessageKind::measurement, h(0));
  CHECK(t.observe(MessageKind::measurement, h(1000)) == Arrival::fresh);
  auto s = t.stats("S1", MessageKind::measurement);
  CHECK(s.missing == 127);  // 873..999 are still in the window
  CHECK(s.abandoned == 999 - 127);
  CHECK(t.observe(MessageKind::measurement, h(900)) == Arrival::late);
  CHECK(t.observe(MessageKind::measurement, h(800)) == Arrival::implausible);  // behind it
  // In order again: each step pushes one open gap out of the window.
  for (std::uint64_t q = 1001; q <= 1010; ++q) t.observe(MessageKind::measurement, h(q));
  s = t.stats("S1", MessageKind::measurement);
  CHECK(s.missing == 127 - 1 - 10);
  CHECK(s.abandoned == 999 - 127 + 10);
  CHECK(s.accepted == 13);
}

TEST_CASE("many far jumps cost no more than in-order numbers: gaps and memory stay bounded") {
  SequenceTracker t;  // the default rules: window 4096, max_jump 2^20
  std::uint64_t seq = 0;
  for (int i = 0; i < 3000; ++i, seq += 1'000'000)
    CHECK(t.observe(MessageKind::measurement, h(seq)) == Arrival::fresh);
  const auto s = t.stats("S1", MessageKind::measurement);
  CHECK(s.accepted == 3000);
  CHECK(s.missing == t.rules().window - 1);
  CHECK(s.missing + s.abandoned == 2999ULL * 999'999ULL);
}

TEST_CASE("no wrap: 2^64-1 is dropped, and old numbers replayed after it stay duplicates") {
  SequenceTracker t;
  for (std::uint64_t q = 0; q <= 10; ++q) t.observe(MessageKind::measurement, h(q));
  CHECK(t.observe(MessageKind::measurement, h(~std::uint64_t{0})) == Arrival::implausible);
  int accepted = 0;
  for (std::uint64_t q = 0; q <= 20; ++q)
    accepted += is_new(t.observe(MessageKind::measurement, h(q)));
  CHECK(accepted == 10);  // 11..20; 0..10 were seen
  const auto s = t.stats("S1", MessageKind::measurement);
  CHECK(s.accepted == 21);
  CHECK(s.duplicates == 11);
  CHECK(s.implausible == 1);
}

TEST_CASE("one implausible jump is not adopted: the sender's real next numbers stay fresh") {
  SequenceTracker t;
  for (std::uint64_t q = 0; q < 5; ++q) t.observe(MessageKind::measurement, h(q));
  CHECK(t.observe(MessageKind::measurement, h(std::uint64_t{1} << 63)) == Arrival::implausible);
  for (std::uint64_t q = 5; q < 10; ++q)
    CHECK(t.observe(MessageKind::measurement, h(q)) == Arrival::fresh);
  const auto s = t.stats("S1", MessageKind::measurement);
  CHECK(s.implausible == 1);
  CHECK(s.duplicates == 0);
  CHECK(s.missing == 0);
  CHECK(s.next_expected == 10);
}

TEST_CASE(
    "a run of consecutive numbers past a jump re-anchors the stream (a sender that lost "
    "that much)") {
  SequenceRules r;
  r.resync_run = 4;
  SequenceTracker t(r);
  t.observe(MessageKind::measurement, h(0));
  const std::uint64_t far = 1ULL << 40;
  for (std::uint64_t k = 0; k < 3; ++k)
    CHECK(t.observe(MessageKind::measurement, h(far + k)) == Arrival::implausible);
  CHECK(t.observe(MessageKind::measurement, h(far + 3)) == Arrival::fresh);
  CHECK(t.observe(MessageKind::measurement, h(far + 4)) == Arrival::fresh);
  const auto s = t.stats("S1", MessageKind::measurement);
  CHECK(s.resyncs == 1);
  CHECK(s.implausible == 3);
  CHECK(s.missing == 0);  // nothing between the two anchors can be known
  CHECK(t.observe(MessageKind::measurement, h(1)) == Arrival::implausible);
}

TEST_CASE("an epoch from the future is dropped and does not lock the sender's real runs out") {
  SequenceRules r;
  r.epoch_limit = [] { return std::uint64_t{1000}; };
  SequenceTracker t(r);
  CHECK(t.observe(MessageKind::measurement, h(0, 10)) == Arrival::fresh);
  CHECK(t.observe(MessageKind::measurement, h(0, ~std::uint64_t{0})) == Arrival::implausible);
  CHECK(t.observe(MessageKind::measurement, h(1, 10)) == Arrival::fresh);
  CHECK(t.observe(MessageKind::measurement, h(0, 11)) == Arrival::fresh);  // a real restart
  const auto s = t.stats("S1", MessageKind::measurement);
  CHECK(s.restarts == 1);
  CHECK(s.stale == 0);
  CHECK(s.implausible == 1);
  CHECK(SequenceRules::default_epoch_limit() > 1'700'000'000'000'000ULL);  // wall clock, in µs
}

TEST_CASE("a base started after the unit counts no gaps before the first number it sees") {
  SequenceTracker t;
  CHECK(t.observe(MessageKind::measurement, h(5000)) == Arrival::fresh);
  CHECK(t.observe(MessageKind::measurement, h(5002)) == Arrival::fresh);
  const auto s = t.stats("S1", MessageKind::measurement);
  CHECK(s.missing == 1);  // 5001, not 0..4999
  CHECK(s.abandoned == 0);
  CHECK(t.observe(MessageKind::measurement, h(4999)) == Arrival::duplicate);
}

TEST_CASE("a new epoch with an implausible first number is not adopted") {
  SequenceTracker t;
  t.observe(MessageKind::measurement, h(0, 5));
  CHECK(t.observe(MessageKind::measurement, h(1ULL << 62, 6)) == Arrival::implausible);
  CHECK(t.observe(MessageKind::measurement, h(1, 5)) == Arrival::fresh);
  CHECK(t.stats("S1", MessageKind::measurement).restarts == 0);
}
