#include "swarmloc/dynamixel/sim/sim_server.hpp"

#include <array>
#include <chrono>

namespace swarmloc::dxl::sim {

SimServer::SimServer(SimBus& bus, hal::ByteStream& port, hal::Clock& clock)
    : bus_(bus), port_(port), clock_(clock) {}

SimServer::~SimServer() {
  stop();
}

void SimServer::start() {
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this] { (void)serve(stop_); });
}

void SimServer::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

hal::Status SimServer::serve(const std::atomic<bool>& stop) {
  std::array<std::uint8_t, 1024> buf{};
  while (!stop.load()) {
    // Wake up now and then to notice `stop`.
    auto r = port_.read_some(buf, clock_.now() + std::chrono::milliseconds(20));
    if (!r) {
      if (r.error().kind == hal::ErrorKind::timeout) continue;
      return std::move(r).error();
    }
    bytes_in_ += *r;
    const hal::TimePoint arrived = clock_.now();
    const std::uint32_t line_baud = line_baud_ ? line_baud_() : 0;
    for (auto& reply : bus_.receive({buf.data(), *r}, arrived, line_baud)) {
      clock_.sleep_until(reply.ready);
      SWARMLOC_TRY(port_.write(reply.bytes));
      ++replies_;
    }
  }
  return {};
}

}  // namespace swarmloc::dxl::sim
