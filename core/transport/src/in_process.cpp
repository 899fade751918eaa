#include "swarmloc/transport/in_process.hpp"

#include <algorithm>

#include "swarmloc/transport/codec.hpp"

namespace swarmloc::transport {

std::unique_ptr<InProcessEndpoint> InProcessBus::connect(std::string name,
                                                         std::size_t inbox_capacity,
                                                         const hal::Clock* receive_clock) {
  std::unique_ptr<InProcessEndpoint> ep(
      new InProcessEndpoint(shared_from_this(), std::move(name),
                            std::max<std::size_t>(inbox_capacity, 1), receive_clock));
  std::lock_guard lock(mutex_);
  endpoints_.push_back(ep.get());
  return ep;
}

std::uint64_t InProcessBus::published() const {
  std::lock_guard lock(mutex_);
  return published_;
}

std::uint64_t InProcessBus::retransmitted() const {
  std::lock_guard lock(mutex_);
  return retransmitted_;
}

void InProcessBus::set_network(const hal::Clock& clock, LinkModel link) {
  std::lock_guard lock(mutex_);
  network_clock_ = &clock;
  link_ = link;
  rng_.seed(link.seed);
}

hal::Status InProcessBus::publish(const std::string& sender, const Message& message) {
  // Same bytes as on the wire: a message that would not survive MQTT does not survive here.
  SWARMLOC_TRY_ASSIGN(auto payload, encode(message));
  SWARMLOC_TRY_ASSIGN(auto decoded, decode(payload));
  auto shared = std::make_shared<const Message>(std::move(decoded));
  const MessageKind kind = kind_of(*shared);
  const std::string& unit = header_of(*shared).unit;
  std::lock_guard lock(mutex_);
  ++published_;
  for (InProcessEndpoint* ep : endpoints_) {
    if (!ep->wants(kind, unit)) continue;
    if (!network_clock_) {
      ep->enqueue(shared);
      continue;
    }
    double delay = link_.latency_s;
    if (link_.jitter_s > 0)
      delay += std::uniform_real_distribution<double>(-link_.jitter_s, link_.jitter_s)(rng_);
    if (link_.loss > 0 && std::bernoulli_distribution(link_.loss)(rng_)) {
      delay += link_.retransmit_s;
      ++retransmitted_;
    }
    hal::TimePoint due =
        network_clock_->now() + std::chrono::duration_cast<hal::Duration>(
                                    std::chrono::duration<double>(std::max(0.0, delay)));
    // One connection per pair delivers in order: a message never overtakes an earlier one.
    auto& last = link_last_[{sender, ep}];
    due = std::max(due, last);
    last = due;
    held_.emplace(std::pair{due, held_count_++}, Held{ep, shared});
  }
  return {};
}

std::size_t InProcessBus::release_due() {
  std::lock_guard lock(mutex_);
  if (!network_clock_) return 0;
  const auto now = network_clock_->now();
  std::size_t n = 0;
  while (!held_.empty() && held_.begin()->first.first <= now) {
    held_.begin()->second.to->enqueue(held_.begin()->second.message);
    held_.erase(held_.begin());
    ++n;
  }
  return n;
}

std::optional<hal::TimePoint> InProcessBus::next_due() const {
  std::lock_guard lock(mutex_);
  if (held_.empty()) return std::nullopt;
  return held_.begin()->first.first;
}

void InProcessBus::detach(InProcessEndpoint* ep) {
  std::lock_guard lock(mutex_);
  endpoints_.erase(std::remove(endpoints_.begin(), endpoints_.end(), ep), endpoints_.end());
  // What was in flight to a process that is gone is gone with it.
  for (auto it = held_.begin(); it != held_.end();)
    it = it->second.to == ep ? held_.erase(it) : std::next(it);
  for (auto it = link_last_.begin(); it != link_last_.end();)
    it = it->first.second == ep ? link_last_.erase(it) : std::next(it);
}

InProcessEndpoint::InProcessEndpoint(std::shared_ptr<InProcessBus> bus, std::string name,
                                     std::size_t inbox_capacity, const hal::Clock* receive_clock)
    : bus_(std::move(bus)),
      name_(std::move(name)),
      inbox_capacity_(inbox_capacity),
      receive_clock_(receive_clock) {}

InProcessEndpoint::~InProcessEndpoint() {
  bus_->detach(this);
}

hal::Status InProcessEndpoint::publish(const Message& message) {
  SWARMLOC_TRY(bus_->publish(name_, message));
  std::lock_guard lock(mutex_);
  ++stats_.published;
  return {};
}

hal::Status InProcessEndpoint::subscribe(MessageKind kind, const std::string& unit,
                                         Handler handler) {
  if (!unit.empty() && !is_valid_id(unit))
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           "subscribe: '" + unit + "' is not a unit id");
  if (!handler)
    return hal::make_error(hal::ErrorKind::invalid_argument, "subscribe: empty handler");
  std::lock_guard lock(mutex_);
  subs_.push_back(Sub{kind, unit, std::move(handler)});
  return {};
}

bool InProcessEndpoint::wants(MessageKind kind, const std::string& unit) const {
  std::lock_guard lock(mutex_);
  return std::any_of(subs_.begin(), subs_.end(), [&](const Sub& s) {
    return s.kind == kind && (s.unit.empty() || s.unit == unit);
  });
}

void InProcessEndpoint::enqueue(const std::shared_ptr<const Message>& m) {
  const hal::TimePoint received = receive_clock_ ? receive_clock_->now() : hal::TimePoint{};
  {
    std::lock_guard lock(mutex_);
    if (inbox_.size() >= inbox_capacity_) {
      inbox_.pop_front();
      ++stats_.inbox_dropped;
    }
    inbox_.push_back({m, received});
  }
  arrived_.notify_one();
}

std::size_t InProcessEndpoint::poll(std::chrono::milliseconds max_wait) {
  std::deque<Arrival> batch;
  std::vector<Sub> subs;
  {
    std::unique_lock lock(mutex_);
    if (inbox_.empty() && max_wait.count() > 0)
      arrived_.wait_for(lock, max_wait, [&] { return !inbox_.empty(); });
    batch.swap(inbox_);
    subs = subs_;  // handlers run unlocked: they may publish or subscribe
  }
  for (const auto& a : batch) {
    const MessageKind kind = kind_of(*a.message);
    const std::string& unit = header_of(*a.message).unit;
    std::optional<Message> stamped;  // a copy only when there is a receive time to add
    if (a.received != hal::TimePoint{}) {
      stamped = *a.message;
      header_of(*stamped).received = a.received;
    }
    const Message& m = stamped ? *stamped : *a.message;
    for (const Sub& s : subs)
      if (s.kind == kind && (s.unit.empty() || s.unit == unit)) s.handler(m);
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
