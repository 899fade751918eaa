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
  [[nodiscard]] int port() const { return port_; }

 private:
  std::string dir_;
  int port_ = 0;
  pid_t pid_ = -1;
};

}  // namespace swarmloc::test
