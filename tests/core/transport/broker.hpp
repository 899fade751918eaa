// Test helper: a private Mosquitto broker on a free 127.0.0.1 port, with persistence so a
// stop/start keeps queued QoS 1 messages (as a deployed broker would).
#pragma once

#include <sys/types.h>
#include <string>

namespace swarmloc::test {

class Broker {
 public:
  Broker();
  ~Broker();
  Broker(const Broker&) = delete;
  Broker& operator=(const Broker&) = delete;

  // Path of the mosquitto binary, or "" when it is not installed.
  static std::string binary();
  bool start();  // true once it accepts connections
  void stop();   // SIGTERM (broker writes its persistence file) and wait
  void kill();   // SIGKILL (a crash: only what it saved before is kept) and wait
  // Seconds between the broker's saves of its in-memory database (mosquitto's
  // autosave_interval; 0 = only at exit; unset: mosquitto's default, 1800). Before start().
  void set_autosave_interval(int seconds) { autosave_s_ = seconds; }
  [[nodiscard]] int port() const { return port_; }

 private:
  std::string dir_;
  int port_ = 0;
  pid_t pid_ = -1;
  int autosave_s_ = -1;
  void end(int signal);
};

}  // namespace swarmloc::test

// In a Catch2 test case: skips it (with a warning) when mosquitto is not installed, else
// starts the broker `b` (a swarmloc::test::Broker in scope as `Broker`).
#define REQUIRE_BROKER(b)                                                               \
  if (Broker::binary().empty()) {                                                       \
    WARN("SKIPPED: mosquitto binary not installed (scripts/install-deps installs it)"); \
    return;                                                                             \
  }                                                                                     \
  REQUIRE((b).start())
