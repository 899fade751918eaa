#include "swarmloc/transport/sequence.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <limits>

namespace swarmloc::transport {

std::string_view to_string(Arrival a) noexcept {
  switch (a) {
    case Arrival::fresh:
      return "fresh";
    case Arrival::late:
      return "late";
    case Arrival::duplicate:
      return "duplicate";
    case Arrival::stale_epoch:
      return "stale_epoch";
    case Arrival::implausible:
      return "implausible";
  }
  return "unknown";
}

std::uint64_t SequenceRules::default_epoch_limit() {
  using namespace std::chrono;
  const auto now = duration_cast<microseconds>(system_clock::now().time_since_epoch()).count();
  return static_cast<std::uint64_t>(now) + 86'400'000'000ULL;
}

SequenceTracker::SequenceTracker(SequenceRules rules) : rules_(std::move(rules)) {
  rules_.window = std::max<std::size_t>(64, (rules_.window + 63) / 64 * 64);
  rules_.resync_run = std::max<std::uint32_t>(1, rules_.resync_run);
  if (!rules_.epoch_limit) rules_.epoch_limit = SequenceRules::default_epoch_limit;
}

bool SequenceTracker::bit(const Stream& s, std::uint64_t seq) const {
  const std::uint64_t slot = seq % rules_.window;
  return (s.seen[slot / 64] >> (slot % 64)) & 1U;
}

void SequenceTracker::set_bit(Stream& s, std::uint64_t seq, bool on) const {
  const std::uint64_t slot = seq % rules_.window;
  const std::uint64_t mask = std::uint64_t{1} << (slot % 64);
  s.seen[slot / 64] = on ? (s.seen[slot / 64] | mask) : (s.seen[slot / 64] & ~mask);
}

// Next expected `next`; nothing before it is a gap.
void SequenceTracker::reset(Stream& s, std::uint64_t next) const {
  s.seen.assign(rules_.window / 64, ~std::uint64_t{0});
  s.stats.next_expected = next;
  s.stats.missing = 0;
  s.run_length = 0;
}

// Marks `count` (< window) slots from `seq`'s as open gaps, a word at a time; returns how many
// of them held a gap already (a number `window` older, never received).
std::uint64_t SequenceTracker::open_gaps(Stream& s, std::uint64_t seq, std::uint64_t count) const {
  std::uint64_t was_open = 0;
  std::uint64_t slot = seq % rules_.window;
  while (count > 0) {
    const std::uint64_t bit0 = slot % 64, n = std::min<std::uint64_t>(count, 64 - bit0);
    const std::uint64_t mask = (n == 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << n) - 1))
                               << bit0;
    std::uint64_t& word = s.seen[slot / 64];
    was_open += n - static_cast<std::uint64_t>(std::popcount(word & mask));
    word &= ~mask;
    count -= n;
    slot = (slot + n) % rules_.window;
  }
  return was_open;
}

// `seq` >= next_expected, at most max_jump ahead: the numbers between become open gaps, the
// ones pushed out of the window abandoned. O(window / 64).
void SequenceTracker::advance(Stream& s, std::uint64_t seq) const {
  StreamStats& st = s.stats;
  const std::uint64_t skipped = seq - st.next_expected;
  if (skipped >= rules_.window) {
    st.abandoned += st.missing + (skipped - (rules_.window - 1));
    s.seen.assign(rules_.window / 64, 0);
    st.missing = rules_.window - 1;
  } else {
    // seq's own slot too: its previous number may have been a gap (set below).
    const std::uint64_t pushed_out = open_gaps(s, st.next_expected, skipped + 1);
    st.abandoned += pushed_out;
    st.missing = st.missing - pushed_out + skipped;
  }
  set_bit(s, seq, true);
  st.next_expected = seq + 1;
}

// Inside the window or at most max_jump ahead of it (2^64-1 never: no wrap).
bool SequenceTracker::plausible(Stream& s, std::uint64_t seq) const {
  const StreamStats& st = s.stats;
  if (seq == std::numeric_limits<std::uint64_t>::max()) return false;
  if (seq >= st.next_expected) return seq - st.next_expected <= rules_.max_jump;
  return st.next_expected - seq <= rules_.window;
}

Arrival SequenceTracker::observe(MessageKind kind, const Header& header) {
  Stream& s = streams_[{header.unit, kind}];
  StreamStats& st = s.stats;
  const std::uint64_t seq = header.seq;
  if (header.epoch > rules_.epoch_limit() || seq == std::numeric_limits<std::uint64_t>::max()) {
    ++st.implausible;
    return Arrival::implausible;
  }
  const bool after_current = s.last_epoch == st.epoch;
  s.last_epoch = header.epoch;
  if (s.started && header.epoch < st.epoch) {
    ++st.stale;
    if (after_current) ++st.interleaved;
    return Arrival::stale_epoch;
  }
  const bool new_run = !s.started || header.epoch > st.epoch;
  // A new run numbers from 0; the first message seen anchors the stream where it is.
  const std::uint64_t from = !s.started ? seq : 0;
  const bool in_range = new_run ? seq - from <= rules_.max_jump : plausible(s, seq);
  if (!in_range) {
    if (s.run_length > 0 && seq == s.run_start + s.run_length) {
      ++s.run_length;
    } else {
      s.run_start = seq;
      s.run_length = 1;
    }
    if (s.run_length < rules_.resync_run) {
      ++st.implausible;
      return Arrival::implausible;
    }
    ++st.resyncs;  // a run of consecutive numbers: the sender really is there now
  }
  if (new_run || !in_range) {
    if (s.started && header.epoch > st.epoch) {
      st.abandoned += st.missing;  // the old run's open gaps can never be filled now
      ++st.restarts;
    }
    const bool resync = !in_range;
    reset(s, resync || !s.started ? seq : 0);
    s.started = true;
    st.epoch = header.epoch;
  }
  s.run_length = 0;
  if (seq >= st.next_expected) {
    advance(s, seq);
    ++st.accepted;
    return Arrival::fresh;
  }
  if (!bit(s, seq)) {
    set_bit(s, seq, true);
    --st.missing;
    ++st.accepted;
    ++st.late;
    return Arrival::late;
  }
  ++st.duplicates;
  return Arrival::duplicate;
}

StreamStats SequenceTracker::stats(const std::string& unit, MessageKind kind) const {
  auto it = streams_.find({unit, kind});
  return it == streams_.end() ? StreamStats{} : it->second.stats;
}

StreamStats SequenceTracker::totals() const {
  StreamStats t;
  for (const auto& [key, s] : streams_) {
    t.accepted += s.stats.accepted;
    t.late += s.stats.late;
    t.duplicates += s.stats.duplicates;
    t.stale += s.stats.stale;
    t.implausible += s.stats.implausible;
    t.resyncs += s.stats.resyncs;
    t.missing += s.stats.missing;
    t.abandoned += s.stats.abandoned;
    t.restarts += s.stats.restarts;
    t.interleaved += s.stats.interleaved;
  }
  return t;
}

}  // namespace swarmloc::transport
