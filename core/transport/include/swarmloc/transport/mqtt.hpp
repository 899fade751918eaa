// MQTT transport on libmosquitto: one topic per unit and message kind,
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
// last_rejection), never delivered. With the shipped broker ACL (deploy/mosquitto) the topic's
// unit level is the authenticated client, so that check is what stops a unit speaking for
// another (stats().spoofed; docs/security.md).
//
// Security (docs/security.md): user name + password (mosquitto_username_pw_set), TLS with the
// broker's certificate verified against `tls.ca_file` and, by default, its host name
// (mosquitto_tls_set / mosquitto_tls_opts_set). A connection the broker refuses for its
// credentials (CONNACK 4 "bad user name or password", 5 "not authorised") or that fails TLS
// verification is retried with the same back-off as an outage, so a fixed broker is picked up
// without a restart, but it is counted (stats().auth_failures / tls_failures) with the reason in
// stats().last_connect_error; `swarmloc unit` and `swarmloc base` stop on it when they have
// never been connected (a misconfigured unit says so instead of waiting forever).
//
// Reaching the broker: every failed attempt is counted (stats().connect_failures) with its
// reason in stats().last_connect_error, "cannot reach broker <host>:<port>: <reason>", the
// reason one of "connection refused", "unknown host '<host>' (DNS: ...)", "timeout: ...", or the
// system's words for anything else (host unreachable, ...); stats().retry_delay_s is the
// back-off before the next attempt. The network thread retries for as long as the transport
// lives; deciding when to give up is the caller's (transport.connect_timeout_s in the apps).
#pragma once

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/result.hpp"
#include "swarmloc/transport/transport.hpp"

namespace swarmloc::transport {

struct MqttConfig {
  std::string host = "127.0.0.1";
  int port = 1883;
  std::string client_id;          // unique per client, an id (see is_valid_id)
  std::string swarm = "default";  // topic level 2
  int keepalive_s = 10;
  bool clean_session = false;
  std::size_t outbox_capacity =
      1024;  // unacknowledged messages kept; beyond: oldest dropped, counted
  std::size_t inbox_capacity = 4096;  // received, not yet polled; beyond: oldest dropped, counted
  unsigned reconnect_delay_s =
      1;  // back-off before the first retry, doubled per failed attempt ...
  unsigned reconnect_delay_max_s =
      4;  // ... up to this (whole seconds); back to the first after a connection
  // A connection attempt still without the broker's CONNACK after this long (a TCP SYN nobody
  // answers, a port that accepts but is no MQTT broker) is abandoned as a timeout and retried.
  unsigned attempt_timeout_s = 10;
  // Stamps every received message (Header::received) on the network thread; nullptr = the
  // monotonic clock. A base on `time: {source: system}` passes the realtime clock.
  const hal::Clock* receive_clock = nullptr;
  std::string username;  // optional broker credentials
  std::string password;  // never logged, never in an error message
  struct Tls {
    std::string ca_file;          // PEM CA the broker's certificate must chain to; set = TLS on
    std::string cert_file;        // optional client certificate (PEM) ...
    std::string key_file;         // ... and its unencrypted key (PEM): both or neither
    std::string version;          // "tlsv1.2" | "tlsv1.3" | "" (libmosquitto default: 1.2 and up)
    bool verify_hostname = true;  // the certificate must name `host` (subjectAltName)
    [[nodiscard]] bool enabled() const { return !ca_file.empty(); }
  } tls;
};

// The broker-security keys of unit.yaml and base.yaml, under `transport:` (docs/security.md):
//   username: S1
//   password_file: secrets/S1      # first line = the password (preferred over `password:`)
//   ca_file: ca.crt                # TLS on; the broker's certificate is verified against it
//   cert_file: S1.crt              # optional client certificate, with key_file
//   key_file: S1.key
//   tls_version: tlsv1.2           # optional: tlsv1.2 | tlsv1.3
//   verify_hostname: true          # default; false only for a broker addressed by a name its
//                                  # certificate does not carry (then anyone with a cert from
//                                  # the CA can pose as the broker)
struct MqttCredentials {
  std::string username;
  std::string password;
  std::string password_file;
  MqttConfig::Tls tls;
};

// Checks the keys without touching the file system: a password needs a user name, password and
// password_file exclude each other, cert_file and key_file go together and need ca_file, the
// TLS version is known. Errors read "<where>.<key>: <why>" (where = "unit.yaml: transport").
hal::Status check_credentials(const MqttCredentials& credentials, std::string_view where);

// check_credentials, then resolves relative paths against `config_dir` (the config file's
// folder), checks every file can be read, reads the password from password_file (first line,
// trailing CR/LF removed, must not be empty) and fills `out`'s username, password and tls.
// A failure names the key and the file, never the password.
hal::Status apply_credentials(const MqttCredentials& credentials,
                              const std::filesystem::path& config_dir, std::string_view where,
                              MqttConfig& out);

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
  // True once every published message was acknowledged by the broker, false after `timeout`.
  // Never true without a connection having been made: an empty outbox of a client that never
  // reached the broker delivered nothing (its subscriptions were never made either).
  bool flush(std::chrono::milliseconds timeout);

  struct Impl;

 private:
  explicit MqttTransport(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace swarmloc::transport
