#include "swarmloc/transport/sequence.hpp"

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
  }
  return "unknown";
}

Arrival SequenceTracker::observe(MessageKind kind, const Header& header) {
  Stream& s = streams_[{header.unit, kind}];
  StreamStats& st = s.stats;
  if (!s.started || header.epoch > st.epoch) {
    if (s.started) {
      // The old run's open gaps can never be filled now.
      st.abandoned += s.gaps.size();
      s.gaps.clear();
      st.missing = 0;
      ++st.restarts;
    }
    s.started = true;
    st.epoch = header.epoch;
    st.next_expected = 0;
  } else if (header.epoch < st.epoch) {
    ++st.stale;
    return Arrival::stale_epoch;
  }

  const std::uint64_t seq = header.seq;
  if (seq >= st.next_expected) {
    // Every number skipped becomes an open gap, bounded so a forged huge seq cannot
    // exhaust memory: only the newest max_open_gaps_ numbers are remembered.
    const std::uint64_t skipped = seq - st.next_expected;
    std::uint64_t first = st.next_expected;
    if (skipped > max_open_gaps_) {
      st.abandoned += skipped - max_open_gaps_;
      first = seq - max_open_gaps_;
    }
    for (std::uint64_t g = first; g < seq; ++g) s.gaps.insert(g);
    while (s.gaps.size() > max_open_gaps_) {
      s.gaps.erase(s.gaps.begin());
      ++st.abandoned;
    }
    st.next_expected = seq + 1;
    st.missing = s.gaps.size();
    ++st.accepted;
    return Arrival::fresh;
  }
  if (s.gaps.erase(seq) == 1) {
    st.missing = s.gaps.size();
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
    t.missing += s.stats.missing;
    t.abandoned += s.stats.abandoned;
    t.restarts += s.stats.restarts;
  }
  return t;
}

}  // namespace swarmloc::transport
