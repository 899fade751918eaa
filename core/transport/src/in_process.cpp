#include "swarmloc/transport/in_process.hpp"

#include <algorithm>

#include "swarmloc/transport/codec.hpp"

namespace swarmloc::transport {

std::unique_ptr<InProcessEndpoint> InProcessBus::connect(std::string name, std::size_t inbox_capacity) {
  std::unique_ptr<InProcessEndpoint> ep(
      new InProcessEndpoint(shared_from_this(), std::move(name), std::max<std::size_t>(inbox_capacity, 1)));
  std::lock_guard lock(mutex_);
  endpoints_.push_back(ep.get());
  return ep;
}

std::uint64_t InProcessBus::published() const {
  std::lock_guard lock(mutex_);
  return published_;
}

hal::Status InProcessBus::publish(const Message& message) {
  // Same bytes as on the wire: a message that would not survive MQTT does not survive here.
  auto payload = encode(message);
  if (!payload) return std::move(payload).error();
  auto decoded = decode(*payload);
  if (!decoded) return std::move(decoded).error();
  auto shared = std::make_shared<const Message>(std::move(*decoded));
  const MessageKind kind = kind_of(*shared);
  const std::string& unit = header_of(*shared).unit;
  std::lock_guard lock(mutex_);
  ++published_;
  for (InProcessEndpoint* ep : endpoints_)
    if (ep->wants(kind, unit)) ep->enqueue(shared);
  return {};
}

void InProcessBus::detach(InProcessEndpoint* ep) {
  std::lock_guard lock(mutex_);
  endpoints_.erase(std::remove(endpoints_.begin(), endpoints_.end(), ep), endpoints_.end());
}

InProcessEndpoint::InProcessEndpoint(std::shared_ptr<InProcessBus> bus, std::string name,
                                     std::size_t inbox_capacity)
    : bus_(std::move(bus)), name_(std::move(name)), inbox_capacity_(inbox_capacity) {}

InProcessEndpoint::~InProcessEndpoint() { bus_->detach(this); }

hal::Status InProcessEndpoint::publish(const Message& message) {
  SWARMLOC_TRY(bus_->publish(message));
  std::lock_guard lock(mutex_);
  ++stats_.published;
  return {};
}

hal::Status InProcessEndpoint::subscribe(MessageKind kind, const std::string& unit, Handler handler) {
  if (!unit.empty() && !is_valid_id(unit))
    return hal::make_error(hal::ErrorKind::invalid_argument, "subscribe: '" + unit + "' is not a unit id");
  if (!handler) return hal::make_error(hal::ErrorKind::invalid_argument, "subscribe: empty handler");
  std::lock_guard lock(mutex_);
  subs_.push_back(Sub{kind, unit, std::move(handler)});
  return {};
}

bool InProcessEndpoint::wants(MessageKind kind, const std::string& unit) const {
  std::lock_guard lock(mutex_);
  return std::any_of(subs_.begin(), subs_.end(),
                     [&](const Sub& s) { return s.kind == kind && (s.unit.empty() || s.unit == unit); });
}

void InProcessEndpoint::enqueue(const std::shared_ptr<const Message>& m) {
  {
    std::lock_guard lock(mutex_);
    if (inbox_.size() >= inbox_capacity_) {
      inbox_.pop_front();
      ++stats_.inbox_dropped;
    }
    inbox_.push_back(m);
  }
  arrived_.notify_one();
}

std::size_t InProcessEndpoint::poll(std::chrono::milliseconds max_wait) {
  std::deque<std::shared_ptr<const Message>> batch;
  std::vector<Sub> subs;
  {
    std::unique_lock lock(mutex_);
    if (inbox_.empty() && max_wait.count() > 0)
      arrived_.wait_for(lock, max_wait, [&] { return !inbox_.empty(); });
    batch.swap(inbox_);
    subs = subs_;  // handlers run unlocked: they may publish or subscribe
  }
  for (const auto& m : batch) {
    const MessageKind kind = kind_of(*m);
    const std::string& unit = header_of(*m).unit;
    for (const Sub& s : subs)
      if (s.kind == kind && (s.unit.empty() || s.unit == unit)) s.handler(*m);
  }
  std::lock_guard lock(mutex_);
  stats_.delivered += batch.size();
  return batch.size();
}

TransportStats InProcessEndpoint::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace swarmloc::transport
