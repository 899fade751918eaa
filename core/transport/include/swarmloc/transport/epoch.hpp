// Where a sender's epoch comes from. An epoch names one run of a sender (messages.hpp): a
// receiver takes a larger one for a restart and drops a smaller one as stale
// (sequence.hpp), so a source must hand out ever larger epochs, also across restarts.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>

namespace swarmloc::transport {

// Called once per run. Copies share their state, so a caller that starts several runs (the
// simulator restarting a unit in-process) hands each run a copy of one source.
using EpochSource = std::function<std::uint64_t()>;

// Microseconds since the Unix epoch on the realtime clock.
inline std::uint64_t wall_clock_us() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

// The processes' source: the wall clock orders the runs of a process started again, on this
// machine or another. Two runs of one source within a microsecond still get increasing
// epochs (safe across threads).
inline EpochSource wall_clock_epochs(std::function<std::uint64_t()> now_us = wall_clock_us) {
  auto last = std::make_shared<std::atomic<std::uint64_t>>(0);
  return [last, now_us = std::move(now_us)] {
    const std::uint64_t now = now_us();
    std::uint64_t prev = last->load(), next = 0;
    do {
      next = std::max(now, prev + 1);
    } while (!last->compare_exchange_weak(prev, next));
    return next;
  };
}

// first, first + 1, ...: the simulator's, so that a seeded run is the same run every time.
inline EpochSource counted_epochs(std::uint64_t first = 1) {
  auto next = std::make_shared<std::atomic<std::uint64_t>>(first);
  return [next] { return next->fetch_add(1); };
}

}  // namespace swarmloc::transport
