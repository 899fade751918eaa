// The transport seam: a unit runtime and the base station publish and subscribe through
// this interface and never know whether the other side is in the same process
// (InProcessBus) or behind an MQTT broker (MqttTransport).
//
// Delivery model, the same for every backend: received messages are queued and handed to
// the subscribed handlers only inside poll(), on the caller's thread, so handlers never run
// concurrently with the caller and may publish themselves.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "swarmloc/hal/result.hpp"
#include "swarmloc/transport/messages.hpp"

namespace swarmloc::transport {

using Handler = std::function<void(const Message&)>;

struct TransportStats {
  std::uint64_t published = 0;       // accepted by publish()
  std::uint64_t delivered = 0;       // handed to handlers by poll()
  std::uint64_t rejected = 0;        // received payloads that failed decode (dropped, counted)
  std::uint64_t inbox_dropped = 0;   // received but dropped because the inbox was full
  std::uint64_t outbox_dropped = 0;  // oldest unsent messages dropped because the outbox was full
  std::uint64_t outbox_size = 0;     // published, not yet acknowledged by the broker
  std::uint64_t connects = 0;        // successful (re)connections
  // Connections the broker closed although it stayed up: the very next attempt was accepted at
  // once. An MQTT 3.1.1 broker ends a session that way when another client connects with the
  // same client id; two processes with one id take the session from each other again and
  // again. A broker restart refuses the next attempt, so it is not counted (but one faster
  // than the reconnect delay would be, once).
  std::uint64_t takeovers = 0;
  std::string last_rejection;  // reason of the newest rejected payload
  std::uint64_t spoofed =
      0;  // rejected: payload's unit/kind is not its topic's (part of `rejected`)
  std::uint64_t auth_failures =
      0;  // connections the broker refused for the credentials (CONNACK 4/5)
  std::uint64_t tls_failures = 0;  // TLS errors while connecting (certificate not verified, ...)
  std::string last_connect_error;  // why the newest failed connection attempt failed (no secrets)
  std::uint64_t connect_failures = 0;  // connection attempts that did not end in a connection
  unsigned retry_delay_s = 0;          // back-off before the next attempt (while not connected)
  // Subscriptions the broker refused (SUBACK 0x80, MQTT 3.1.1 §3.9.3: its ACL may not let this
  // client read the topic; Mosquitto's acl_file filters deliveries instead, other brokers refuse).
  std::uint64_t subscriptions_refused = 0;
  std::string last_refused_subscription;  // the topic of the newest refused one
};

class Transport {
 public:
  virtual ~Transport() = default;
  // Sends to swarmloc/<swarm>/<unit>/<kind> (unit = the message header's unit). Fails with
  // invalid_argument, naming the field, for a message the codec would reject.
  virtual hal::Status publish(const Message& message) = 0;
  // Every message of `kind` about `unit` ("" = about any unit).
  virtual hal::Status subscribe(MessageKind kind, const std::string& unit, Handler handler) = 0;
  // Runs handlers for queued messages; waits up to `max_wait` for the first one.
  // Returns how many messages were delivered.
  virtual std::size_t poll(std::chrono::milliseconds max_wait = std::chrono::milliseconds{0}) = 0;
  [[nodiscard]] virtual bool connected() const = 0;
  [[nodiscard]] virtual TransportStats stats() const = 0;
};

}  // namespace swarmloc::transport
