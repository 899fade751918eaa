// Receiver-side sequence accounting: tells a gap from a duplicate per stream (unit, kind).
//
// A sender numbers each stream 0, 1, 2, ... within an epoch (one run of the sender). QoS 1
// and the outbox resend after a reconnect deliver at least once, so the receiver sees
// duplicates and, across a reconnect, late arrivals that fill an earlier gap. The tracker
// classifies every arrival and keeps the counts a base station reports (nothing
// lost or duplicated beyond what a fault destroyed).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "swarmloc/transport/messages.hpp"

namespace swarmloc::transport {

enum class Arrival : std::uint8_t {
  fresh,        // next in order, or ahead of it (the skipped numbers become open gaps)
  late,         // fills an open gap: new data, arrived out of order
  duplicate,    // already seen, or older than the window: drop it
  stale_epoch,  // from an epoch older than the stream's current one: drop it
  implausible,  // a jump no sender makes, or an epoch from the future: drop it, adopt nothing
};
std::string_view to_string(Arrival a) noexcept;

// True when the message carries data not seen before and should be processed.
constexpr bool is_new(Arrival a) noexcept {
  return a == Arrival::fresh || a == Arrival::late;
}

struct StreamStats {
  std::uint64_t epoch = 0;
  std::uint64_t accepted = 0;  // fresh + late
  std::uint64_t late = 0;
  std::uint64_t duplicates = 0;
  std::uint64_t stale = 0;        // stale_epoch arrivals
  std::uint64_t implausible = 0;  // implausible arrivals (jump or future epoch), dropped
  std::uint64_t resyncs = 0;      // runs of consecutive numbers after a jump, adopted
  std::uint64_t missing = 0;      // gaps still open now (seq numbers never received)
  std::uint64_t abandoned = 0;    // gaps given up: older than the window, or their epoch ended
  std::uint64_t restarts = 0;     // epoch changes seen after the first message
  // Stale-epoch arrivals right after one of the current epoch: the older run still sends while
  // the newer one does, i.e. two processes run with one unit id. A restart leaves at most a
  // straggler or two; a second process adds one each time their streams alternate.
  std::uint64_t interleaved = 0;
  std::uint64_t next_expected = 0;
};

// The rules, per stream (unit, kind); every arrival costs O(window / 64) at most, whatever the
// numbers:
// - The first message seen of a stream anchors it: numbers before it are not gaps (a base
//   started after the unit cannot know what it missed). A new epoch starts at 0 after it.
// - Open gaps are the numbers not received among the last `window` below the next expected
//   one; a gap that falls out of the window is abandoned (counted).
// - No wrap: a number more than `max_jump` ahead of the next expected one (2^64-1 among them)
//   is implausible: dropped, counted, and not adopted, so one bogus number cannot make the
//   sender's real next messages duplicates. Only `resync_run` consecutive numbers there (a
//   sender that really lost that much) re-anchor the stream.
// - An epoch above `epoch_limit()` (the receiver's own clock: epochs are microseconds of the
//   sender's wall clock, see epoch.hpp) is implausible, so an epoch from the future cannot
//   lock the sender's real runs out as stale.
struct SequenceRules {
  std::size_t window = 4096;                        // sequence numbers remembered per stream
  std::uint64_t max_jump = std::uint64_t{1} << 20;  // ~9.7 h of measurements at 30 Hz
  std::uint32_t resync_run = 8;
  std::function<std::uint64_t()> epoch_limit = default_epoch_limit;

  // The receiver's wall clock plus one day, in microseconds.
  static std::uint64_t default_epoch_limit();
};

class SequenceTracker {
 public:
  explicit SequenceTracker(SequenceRules rules = {});

  Arrival observe(MessageKind kind, const Header& header);
  Arrival observe(const Message& m) { return observe(kind_of(m), header_of(m)); }

  [[nodiscard]] StreamStats stats(const std::string& unit, MessageKind kind) const;
  [[nodiscard]] StreamStats totals() const;  // summed over streams (epoch, next_expected = 0)
  [[nodiscard]] const SequenceRules& rules() const { return rules_; }

 private:
  struct Stream {
    StreamStats stats;
    bool started = false;
    // Bit (seq % window) for seq in [next_expected - window, next_expected): 1 = received or
    // not a gap, 0 = open gap.
    std::vector<std::uint64_t> seen;
    std::uint64_t last_epoch = 0;  // the previous plausible arrival's
    std::uint64_t run_start = 0;   // a run of consecutive numbers past an implausible jump
    std::uint32_t run_length = 0;
  };
  void reset(Stream& s, std::uint64_t seq) const;
  void advance(Stream& s, std::uint64_t seq) const;
  std::uint64_t open_gaps(Stream& s, std::uint64_t seq, std::uint64_t count) const;
  [[nodiscard]] bool plausible(Stream& s, std::uint64_t seq) const;
  [[nodiscard]] bool bit(const Stream& s, std::uint64_t seq) const;
  void set_bit(Stream& s, std::uint64_t seq, bool on) const;

  SequenceRules rules_;
  std::map<std::pair<std::string, MessageKind>, Stream> streams_;
};

}  // namespace swarmloc::transport
