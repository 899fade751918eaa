// Receiver-side sequence accounting: tells a gap from a duplicate per stream (unit, kind).
//
// A sender numbers each stream 0, 1, 2, ... within an epoch (one run of the sender). QoS 1
// and the outbox resend after a reconnect deliver at least once, so the receiver sees
// duplicates and, across a reconnect, late arrivals that fill an earlier gap. The tracker
// classifies every arrival and keeps the counts a base station reports (nothing
// lost or duplicated beyond what a fault destroyed).
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <utility>

#include "swarmloc/transport/messages.hpp"

namespace swarmloc::transport {

enum class Arrival : std::uint8_t {
  fresh,        // next in order, or ahead of it (the skipped numbers become open gaps)
  late,         // fills an open gap: new data, arrived out of order
  duplicate,    // already seen: drop it
  stale_epoch,  // from an epoch older than the stream's current one: drop it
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
  std::uint64_t stale = 0;      // stale_epoch arrivals
  std::uint64_t missing = 0;    // gaps still open now (seq numbers never received)
  std::uint64_t abandoned = 0;  // gaps given up: too old for the window, or their epoch ended
  std::uint64_t restarts = 0;   // epoch changes seen after the first message
  std::uint64_t next_expected = 0;
};

class SequenceTracker {
 public:
  // `max_open_gaps` bounds memory: beyond it the oldest open gaps are abandoned (counted).
  explicit SequenceTracker(std::size_t max_open_gaps = 65536) : max_open_gaps_(max_open_gaps) {}

  Arrival observe(MessageKind kind, const Header& header);
  Arrival observe(const Message& m) { return observe(kind_of(m), header_of(m)); }

  [[nodiscard]] StreamStats stats(const std::string& unit, MessageKind kind) const;
  [[nodiscard]] StreamStats totals() const;  // summed over streams (epoch, next_expected = 0)

 private:
  struct Stream {
    StreamStats stats;
    bool started = false;
    std::set<std::uint64_t> gaps;
  };
  std::size_t max_open_gaps_;
  std::map<std::pair<std::string, MessageKind>, Stream> streams_;
};

}  // namespace swarmloc::transport
