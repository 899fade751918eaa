// In-process transport: `swarmloc sim` runs every unit and the base in one process, each
// with its own endpoint on one shared bus. Payloads go through the same JSON codec as on
// MQTT (encode on publish, decode once per message), so an in-process run exercises exactly
// the validation a deployment does.
//
// The network between the endpoints can be modelled (set_network): every delivery is held for
// a one-way latency ± jitter, and with probability `loss` for a TCP retransmission timeout on
// top (MQTT QoS 1 runs over TCP: a lost segment arrives late, not never), in publish order per
// (sender, receiver) pair as one TCP connection delivers. Held deliveries reach their inboxes
// when the owner of the network clock calls release_due() at their time (the harness steps to
// next_due()), stamped with the receiving endpoint's clock: the receive time a real network
// thread would take.
#pragma once

#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "swarmloc/hal/clock.hpp"

#include "swarmloc/transport/transport.hpp"

namespace swarmloc::transport {

class InProcessBus;

class InProcessEndpoint final : public Transport {
 public:
  ~InProcessEndpoint() override;
  hal::Status publish(const Message& message) override;
  hal::Status subscribe(MessageKind kind, const std::string& unit, Handler handler) override;
  std::size_t poll(std::chrono::milliseconds max_wait) override;
  [[nodiscard]] bool connected() const override { return true; }
  [[nodiscard]] TransportStats stats() const override;
  [[nodiscard]] const std::string& name() const { return name_; }

 private:
  friend class InProcessBus;
  InProcessEndpoint(std::shared_ptr<InProcessBus> bus, std::string name, std::size_t inbox_capacity,
                    const hal::Clock* receive_clock);
  bool wants(MessageKind kind, const std::string& unit) const;
  void enqueue(const std::shared_ptr<const Message>& m);

  struct Arrival {
    std::shared_ptr<const Message> message;
    hal::TimePoint received{};  // zero: no receive clock
  };

  struct Sub {
    MessageKind kind;
    std::string unit;
    Handler handler;
  };
  std::shared_ptr<InProcessBus> bus_;
  std::string name_;
  std::size_t inbox_capacity_;
  const hal::Clock* receive_clock_;
  mutable std::mutex mutex_;
  std::condition_variable arrived_;
  std::vector<Sub> subs_;
  std::deque<Arrival> inbox_;
  TransportStats stats_;
};

// The network between endpoints (docs/simulator.md, `deployment:`).
struct LinkModel {
  double latency_s = 0.0;     // one way
  double jitter_s = 0.0;      // uniform in ±jitter around the latency (never below 0)
  double loss = 0.0;          // probability a delivery needs a retransmission
  double retransmit_s = 0.2;  // the retransmission's extra delay (Linux's minimum TCP RTO)
  std::uint64_t seed = 1;
};

class InProcessBus : public std::enable_shared_from_this<InProcessBus> {
 public:
  static std::shared_ptr<InProcessBus> create() {
    return std::shared_ptr<InProcessBus>(new InProcessBus());
  }
  // A new endpoint; it sees every message published on the bus after it subscribes
  // (including its own). `inbox_capacity` bounds its queue; overflow drops the oldest.
  // `receive_clock`, if given, stamps every message it receives (Header::received).
  std::unique_ptr<InProcessEndpoint> connect(std::string name, std::size_t inbox_capacity = 4096,
                                             const hal::Clock* receive_clock = nullptr);

  // From now on deliveries are held as `link` says, timed on `clock` (which must outlive the bus).
  void set_network(const hal::Clock& clock, LinkModel link);
  // Hands every held delivery due at the network clock's now to its inbox; returns how many.
  std::size_t release_due();
  // When the next held delivery is due (nullopt: none held).
  [[nodiscard]] std::optional<hal::TimePoint> next_due() const;

  // Total messages published on the bus.
  [[nodiscard]] std::uint64_t published() const;
  // Deliveries that needed a retransmission (the modelled loss).
  [[nodiscard]] std::uint64_t retransmitted() const;

 private:
  friend class InProcessEndpoint;
  InProcessBus() = default;
  hal::Status publish(const std::string& sender, const Message& message);
  void detach(InProcessEndpoint* ep);

  struct Held {
    InProcessEndpoint* to;
    std::shared_ptr<const Message> message;
  };
  mutable std::mutex mutex_;
  std::vector<InProcessEndpoint*> endpoints_;
  std::uint64_t published_ = 0;
  const hal::Clock* network_clock_ = nullptr;
  LinkModel link_;
  std::mt19937_64 rng_;
  std::multimap<std::pair<hal::TimePoint, std::uint64_t>, Held> held_;  // (due, publish order)
  std::map<std::pair<std::string, InProcessEndpoint*>, hal::TimePoint> link_last_;  // FIFO per pair
  std::uint64_t held_count_ = 0, retransmitted_ = 0;
};

}  // namespace swarmloc::transport
