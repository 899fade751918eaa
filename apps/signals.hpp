// Ctrl-C and SIGTERM ask a long-running subcommand (unit, base, dxl monitor, dxl-sim) to leave
// its loop and shut down cleanly: devices released, final statistics printed. One process runs
// one subcommand, so one flag serves them all.
#pragma once

#include <atomic>
#include <csignal>

namespace swarmloc::app {

// Set by SIGINT / SIGTERM once stop_on_signals() routed them here; a lock-free atomic is one
// of the few things a signal handler may touch.
inline std::atomic<bool> g_stop_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" inline void request_stop(int) {
  g_stop_requested = true;
}

// Clears the flag and routes SIGINT and SIGTERM to it; returns the flag to poll.
inline std::atomic<bool>& stop_on_signals() {
  g_stop_requested = false;
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  return g_stop_requested;
}

}  // namespace swarmloc::app
