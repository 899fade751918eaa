// MQTT transport on libmosquitto (DESIGN.md §5): one topic per unit and message kind,
// swarmloc/<swarm>/<unit>/measurement|pose|schedule, QoS 1, versioned JSON payloads.
//
// Delivery is at least once: every published message stays in a bounded outbox until the
// broker acknowledges it (PUBACK); after a reconnect everything unacknowledged is sent
// again. The receiver therefore sees duplicates, which SequenceTracker filters by
// (epoch, seq). With clean_session = false the broker also keeps this client's
// subscriptions and queues QoS 1 messages for it while it is away.
//
// Received payloads are decoded on the network thread; a payload that fails validation, or
// whose unit/kind does not match the topic it came on, is dropped and counted (stats().rejected,
// last_rejection), never delivered.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "swarmloc/hal/result.hpp"
#include "swarmloc/transport/transport.hpp"

namespace swarmloc::transport {

struct MqttConfig {
  std::string host = "127.0.0.1";
  int port = 1883;
  std::string client_id;              // unique per client, an id (see is_valid_id)
  std::string swarm = "default";      // topic level 2
  int keepalive_s = 10;
  bool clean_session = false;
  std::size_t outbox_capacity = 1024; // unacknowledged messages kept; beyond: oldest dropped, counted
  std::size_t inbox_capacity = 4096;  // received, not yet polled; beyond: oldest dropped, counted
  unsigned reconnect_delay_s = 1;     // libmosquitto's reconnect back-off (whole seconds)
  unsigned reconnect_delay_max_s = 4;
  std::string username;               // optional broker credentials
  std::string password;
};

// Whether this build has the MQTT backend (libmosquitto was found at configure time).
bool mqtt_available() noexcept;

class MqttTransport final : public Transport {
 public:
  // Starts the network thread and the first connection attempt; the connection itself may
  // come up later (see wait_connected) and is re-established automatically when lost.
  static hal::Result<std::unique_ptr<MqttTransport>> create(const MqttConfig& config);
  ~MqttTransport() override;
  MqttTransport(const MqttTransport&) = delete;
  MqttTransport& operator=(const MqttTransport&) = delete;

  hal::Status publish(const Message& message) override;
  hal::Status subscribe(MessageKind kind, const std::string& unit, Handler handler) override;
  std::size_t poll(std::chrono::milliseconds max_wait) override;
  [[nodiscard]] bool connected() const override;
  [[nodiscard]] TransportStats stats() const override;

  // True once connected (and subscriptions acknowledged), false after `timeout`.
  bool wait_connected(std::chrono::milliseconds timeout);
  // True once every published message was acknowledged by the broker.
  bool flush(std::chrono::milliseconds timeout);

  struct Impl;

 private:
  explicit MqttTransport(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace swarmloc::transport
