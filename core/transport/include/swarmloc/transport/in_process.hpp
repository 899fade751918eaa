// In-process transport: `swarmloc sim` runs every unit and the base in one process, each
// with its own endpoint on one shared bus. Payloads go through the same JSON codec as on
// MQTT (encode on publish, decode once per message), so an in-process run exercises exactly
// the validation a deployment does.
#pragma once

#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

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
  InProcessEndpoint(std::shared_ptr<InProcessBus> bus, std::string name, std::size_t inbox_capacity);
  bool wants(MessageKind kind, const std::string& unit) const;
  void enqueue(const std::shared_ptr<const Message>& m);

  struct Sub {
    MessageKind kind;
    std::string unit;
    Handler handler;
  };
  std::shared_ptr<InProcessBus> bus_;
  std::string name_;
  std::size_t inbox_capacity_;
  mutable std::mutex mutex_;
  std::condition_variable arrived_;
  std::vector<Sub> subs_;
  std::deque<std::shared_ptr<const Message>> inbox_;
  TransportStats stats_;
};

class InProcessBus : public std::enable_shared_from_this<InProcessBus> {
 public:
  static std::shared_ptr<InProcessBus> create() { return std::shared_ptr<InProcessBus>(new InProcessBus()); }
  // A new endpoint; it sees every message published on the bus after it subscribes
  // (including its own). `inbox_capacity` bounds its queue; overflow drops the oldest.
  std::unique_ptr<InProcessEndpoint> connect(std::string name, std::size_t inbox_capacity = 4096);

  // Total messages published on the bus.
  [[nodiscard]] std::uint64_t published() const;

 private:
  friend class InProcessEndpoint;
  InProcessBus() = default;
  hal::Status publish(const Message& message);
  void detach(InProcessEndpoint* ep);

  mutable std::mutex mutex_;
  std::vector<InProcessEndpoint*> endpoints_;
  std::uint64_t published_ = 0;
};

}  // namespace swarmloc::transport
