// Serves a SimBus on a real byte stream, typically the master side of a pseudo-terminal, so
// the driver on the slave side runs through the real termios backend byte for byte.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <thread>

#include "swarmloc/dynamixel/sim/sim_bus.hpp"
#include "swarmloc/hal/byte_stream.hpp"
#include "swarmloc/hal/clock.hpp"

namespace swarmloc::dxl::sim {

struct ServerStats {
  std::uint64_t bytes_in = 0;
  std::uint64_t replies = 0;
};

class SimServer {
 public:
  // `clock` paces the replies (Return Delay Time + wire time at the servos' baud rate).
  SimServer(SimBus& bus, hal::ByteStream& port, hal::Clock& clock);
  ~SimServer();
  SimServer(const SimServer&) = delete;
  SimServer& operator=(const SimServer&) = delete;

  // The host's line speed, asked for every chunk of bytes (e.g. PtyPair::slave_baud): a servo
  // whose Baud Rate item differs hears only noise and stays silent, as on a real bus. Without
  // it (or when it returns 0) every servo hears the host. Set before start().
  void set_line_baud(std::function<std::uint32_t()> line_baud) {
    line_baud_ = std::move(line_baud);
  }

  // Runs serve() in a background thread until stop() (or destruction).
  void start();
  void stop();
  // Serves until `stop` becomes true or the port fails; returns the failure, if any.
  hal::Status serve(const std::atomic<bool>& stop);
  [[nodiscard]] ServerStats stats() const noexcept { return {bytes_in_.load(), replies_.load()}; }

 private:
  SimBus& bus_;
  hal::ByteStream& port_;
  hal::Clock& clock_;
  std::function<std::uint32_t()> line_baud_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> bytes_in_{0};
  std::atomic<std::uint64_t> replies_{0};
  std::thread thread_;
};

}  // namespace swarmloc::dxl::sim
