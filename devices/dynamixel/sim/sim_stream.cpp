#include "swarmloc/dynamixel/sim/sim_stream.hpp"

#include <algorithm>
#include <cstring>

namespace swarmloc::dxl::sim {

SimStream::SimStream(SimBus& bus, hal::Clock& clock, std::uint32_t baud)
    : bus_(bus), clock_(clock), baud_(baud) {}

void SimStream::push_bytes(std::vector<std::uint8_t> bytes, hal::TimePoint at) {
  auto it = std::upper_bound(pending_.begin() + (offset_ > 0 ? 1 : 0), pending_.end(), at,
                             [](hal::TimePoint t, const TimedBytes& b) { return t < b.ready; });
  pending_.insert(it, TimedBytes{at, std::move(bytes)});
}

hal::Status SimStream::do_write(std::span<const std::uint8_t> data) {
  last_written_.assign(data.begin(), data.end());
  // The servos have the whole packet once its last byte is on the wire.
  const hal::TimePoint arrived = clock_.now() + hal::Duration{wire_time_ns(data.size(), baud_)};
  for (auto& r : bus_.receive(data, arrived, baud_)) push_bytes(std::move(r.bytes), r.ready);
  return {};
}

hal::Result<std::size_t> SimStream::do_read_some(std::span<std::uint8_t> buffer,
                                                 hal::TimePoint deadline) {
  const hal::TimePoint now = clock_.now();
  if (babble_) {
    if (now >= deadline) return hal::make_error(hal::ErrorKind::timeout, "sim: read timed out");
    // Junk never forms a header (no 0xFF); it arrives at the line rate.
    const std::size_t n = std::min<std::size_t>(buffer.size(), 16);
    for (std::size_t i = 0; i < n; ++i) buffer[i] = babble_byte_++ & 0x7F;
    clock_.sleep_until(std::min(deadline, now + hal::Duration{wire_time_ns(n, baud_)}));
    return n;
  }
  if (pending_.empty() || pending_.front().ready > deadline) {
    clock_.sleep_until(deadline);
    return hal::make_error(hal::ErrorKind::timeout, "sim: read timed out");
  }
  TimedBytes& front = pending_.front();
  if (front.ready > now) clock_.sleep_until(front.ready);
  const std::size_t n = std::min(buffer.size(), front.bytes.size() - offset_);
  std::memcpy(buffer.data(), front.bytes.data() + offset_, n);
  offset_ += n;
  if (offset_ == front.bytes.size()) {
    pending_.pop_front();
    offset_ = 0;
  }
  return n;
}

hal::Result<std::size_t> SimStream::do_flush_input() {
  const hal::TimePoint now = clock_.now();
  std::size_t dropped = 0;
  while (!pending_.empty() && pending_.front().ready <= now) {
    dropped += pending_.front().bytes.size() - offset_;
    offset_ = 0;
    pending_.pop_front();
  }
  return dropped;
}

}  // namespace swarmloc::dxl::sim
