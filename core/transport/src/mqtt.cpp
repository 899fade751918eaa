// MQTT backend: the only swarmloc core file that includes a vendor header (mosquitto.h).
#include "swarmloc/transport/mqtt.hpp"

#include <fmt/format.h>
#include <mosquitto.h>

#include <netdb.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "swarmloc/transport/codec.hpp"

namespace swarmloc::transport {

bool mqtt_available() noexcept {
  return true;
}

namespace {

constexpr int kQos = 1;  // at least once; duplicates are filtered by (epoch, seq)

hal::Error mosq_error(std::string what, int rc) {
  const hal::ErrorKind kind = rc == MOSQ_ERR_NO_CONN || rc == MOSQ_ERR_CONN_LOST
                                  ? hal::ErrorKind::disconnected
                              : rc == MOSQ_ERR_INVAL ? hal::ErrorKind::invalid_argument
                                                     : hal::ErrorKind::io;
  return hal::make_error(kind, fmt::format("mqtt: {}: {}", what, mosquitto_strerror(rc)));
}

// An encrypted client key would make OpenSSL prompt on the terminal from the network thread;
// refuse it instead (the key file must be unencrypted, readable only by the unit's user).
int no_key_passphrase(char*, int, int, void*) {
  return 0;
}

hal::Status configure_tls(mosquitto* mosq, const MqttConfig& config) {
  const auto& t = config.tls;
  if (!t.enabled()) {
    if (!t.cert_file.empty() || !t.key_file.empty() || !t.version.empty())
      return hal::make_error(hal::ErrorKind::invalid_argument,
                             "mqtt.tls.ca_file: missing: TLS settings given without the CA");
    return {};
  }
  if (t.cert_file.empty() != t.key_file.empty())
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           "mqtt.tls: a client certificate needs both cert_file and key_file");
  if (!t.version.empty() && t.version != "tlsv1.2" && t.version != "tlsv1.3")
    return hal::make_error(
        hal::ErrorKind::invalid_argument,
        fmt::format("mqtt.tls.version: '{}' unknown (tlsv1.2, tlsv1.3)", t.version));
  int rc = mosquitto_tls_set(mosq, t.ca_file.c_str(), nullptr,
                             t.cert_file.empty() ? nullptr : t.cert_file.c_str(),
                             t.key_file.empty() ? nullptr : t.key_file.c_str(), no_key_passphrase);
  if (rc != MOSQ_ERR_SUCCESS)
    return hal::make_error(
        hal::ErrorKind::invalid_argument,
        fmt::format("mqtt.tls: ca_file '{}'{}: {}", t.ca_file,
                    t.cert_file.empty()
                        ? ""
                        : fmt::format(", cert_file '{}', key_file '{}'", t.cert_file, t.key_file),
                    rc == MOSQ_ERR_INVAL ? "a file cannot be read" : mosquitto_strerror(rc)));
  // SSL_VERIFY_PEER (1): the handshake fails unless the broker's chain verifies against ca_file.
  rc = mosquitto_tls_opts_set(mosq, 1, t.version.empty() ? nullptr : t.version.c_str(), nullptr);
  if (rc != MOSQ_ERR_SUCCESS) return mosq_error("tls_opts_set", rc);
  rc = mosquitto_tls_insecure_set(mosq, !t.verify_hostname);
  if (rc != MOSQ_ERR_SUCCESS) return mosq_error("tls_insecure_set", rc);
  return {};
}

void init_library_once() {
  static std::once_flag once;
  std::call_once(once, [] { mosquitto_lib_init(); });
}

}  // namespace

struct MqttTransport::Impl {
  struct Sub {
    MessageKind kind;
    std::string unit;
    std::string topic;
    Handler handler;
  };
  struct Pending {
    std::string topic;
    std::string payload;
    int mid = -1;  // -1: not handed to libmosquitto on the current connection
  };

  MqttConfig config;
  mosquitto* mosq = nullptr;

  // Our own network thread and reconnect loop around mosquitto_loop, instead of
  // mosquitto_loop_start / loop_forever: libmosquitto's loop gives up for good on an error it
  // deems fatal (MOSQ_ERR_TLS: a certificate that does not verify), which would leave a unit
  // silently offline until restarted, and it retries a refused or unresolvable reconnect inside
  // itself without telling anyone why. Here every failed attempt is counted with its reason
  // (host, port, refused / unknown host / timeout / TLS / auth) and retried with a doubling
  // back-off, so a broker that comes up, or whose certificate is fixed, is picked up like after
  // an outage, and the process above can say what is wrong.
  std::thread network;
  std::atomic<bool> stopping{false};
  std::mutex stop_mutex;
  std::condition_variable stop_cv;
  std::atomic<bool> attempt_connected{false};  // the current attempt got its CONNACK
  std::atomic<int> disconnect_errno{
      0};  // errno as on_disconnect saw it (before libmosquitto closes the socket)
  // The broker closed an established connection (the socket read EOF: MOSQ_ERR_CONN_LOST);
  // whether it was taken over shows in the next attempt (on_connect, note_attempt_failed).
  std::atomic<bool> closed_by_broker{false};

  // `rc`, `err`: the first attempt's (mosquitto_connect_async's return code and errno).
  void network_loop(int rc, int err) {
    const unsigned first_delay = std::max(1u, config.reconnect_delay_s);
    const unsigned max_delay = std::max(first_delay, config.reconnect_delay_max_s);
    unsigned delay = first_delay;
    auto started = std::chrono::steady_clock::now();
    while (!stopping) {
      bool timed_out = false;
      if (rc == MOSQ_ERR_SUCCESS) {
        errno = 0;
        rc = mosquitto_loop(mosq, 100, 1);
        const int loop_errno = errno;
        const int callback_errno = disconnect_errno.exchange(0);
        err = rc != MOSQ_ERR_ERRNO ? 0 : callback_errno != 0 ? callback_errno : loop_errno;
        if (rc == MOSQ_ERR_SUCCESS) {
          if (attempt_connected) {
            delay = first_delay;
            continue;
          }
          // A TCP connect nobody answers stays pending for minutes; a port that accepts but
          // is no broker never sends a CONNACK.
          if (std::chrono::steady_clock::now() - started <
              std::chrono::seconds(std::max(1u, config.attempt_timeout_s)))
            continue;
          timed_out = true;
        }
      }
      if (stopping) break;
      const bool lost = attempt_connected.exchange(false);
      if (lost) {
        delay = first_delay;  // an outage after a connection: try again soon
      } else {
        note_attempt_failed(
            timed_out
                ? fmt::format("cannot reach broker {}:{}: timeout: no answer within {} s",
                              config.host, config.port, std::max(1u, config.attempt_timeout_s))
                : describe_failure(rc, err),
            rc == MOSQ_ERR_TLS, delay);
      }
      {
        std::unique_lock lock(stop_mutex);
        stop_cv.wait_for(lock, std::chrono::seconds(delay), [&] { return stopping.load(); });
      }
      if (stopping) break;
      if (!lost) delay = std::min(2 * delay, max_delay);
      {
        std::lock_guard lock(error_mutex);
        attempt_reason = false;
      }
      started = std::chrono::steady_clock::now();
      // Asynchronous: a pending TCP connect must not keep the thread from seeing `stopping`.
      errno = 0;
      rc = mosquitto_reconnect_async(mosq);
      err = errno;
    }
  }

  std::string describe_failure(int rc, int err) const {
    std::string why;
    switch (rc) {
      case MOSQ_ERR_EAI:
        // getaddrinfo's code, which libmosquitto leaves in errno.
        why = err == EAI_NONAME || err == EAI_NODATA || err == EAI_FAIL
                  ? fmt::format("unknown host '{}' (DNS: {})", config.host, gai_strerror(err))
                  : fmt::format("DNS lookup of '{}' failed: {}", config.host, gai_strerror(err));
        break;
      case MOSQ_ERR_ERRNO:
        why = err == ECONNREFUSED ? std::string("connection refused")
              : err == ETIMEDOUT  ? std::string("timeout: the TCP connection was not answered")
              : err != 0          ? std::string(std::strerror(err))
                                  : std::string(mosquitto_strerror(rc));
        break;
      case MOSQ_ERR_TLS:
        return fmt::format("TLS with broker {}:{}: the handshake failed", config.host, config.port);
      case MOSQ_ERR_CONN_REFUSED:
        why = "the broker refused the connection";
        break;
#if LIBMOSQUITTO_VERSION_NUMBER >= 2000000
      case MOSQ_ERR_KEEPALIVE:
        // libmosquitto's own give-up on a connection that stays silent past keepalive_s: when
        // it beats attempt_timeout_s to it, it is the same timeout.
        why = fmt::format("timeout: no answer within {} s", config.keepalive_s);
        break;
#endif
      default:
        why = mosquitto_strerror(rc);
    }
    if (!why.empty() && why[0] >= 'A' && why[0] <= 'Z' &&
        (why.size() < 2 || (why[1] >= 'a' && why[1] <= 'z')))
      why[0] = static_cast<char>(why[0] - 'A' +
                                 'a');  // "Network is unreachable" reads as part of the sentence
    return fmt::format("cannot reach broker {}:{}: {}", config.host, config.port, why);
  }

  mutable std::mutex mutex;
  std::condition_variable changed;
  bool is_connected = false;
  std::map<int, std::string>
      subscribing;  // message id -> topic, until its SUBACK (pending while non-empty)
  std::vector<Sub> subs;
  std::deque<Pending> outbox;
  std::deque<Message> inbox;
  TransportStats stats;  // without the connect-error fields below

  // Connection failures have a mutex of their own: the log callback may run inside any
  // libmosquitto call, including those made with `mutex` held, and must never wait for it.
  mutable std::mutex error_mutex;
  std::uint64_t auth_failures = 0, tls_failures = 0, connect_failures = 0;
  unsigned retry_delay_s = 0;
  std::string last_connect_error;
  bool attempt_reason = false;  // a callback already said why the current attempt failed
  void note_connect_error(bool auth, bool tls, std::string message) {
    std::lock_guard lock(error_mutex);
    auth_failures += auth ? 1 : 0;
    tls_failures += tls ? 1 : 0;
    last_connect_error = std::move(message);
    attempt_reason = true;
  }
  // The network loop's verdict on an attempt; the reason from the CONNACK or the TLS log, when
  // there was one, is more precise than the loop's return code and is kept.
  void note_attempt_failed(std::string reason, bool tls, unsigned next_delay_s) {
    closed_by_broker = false;  // the broker is gone (restarting), not serving another client
    std::lock_guard lock(error_mutex);
    ++connect_failures;
    retry_delay_s = next_delay_s;
    if (!attempt_reason) {
      tls_failures += tls ? 1 : 0;
      last_connect_error = std::move(reason);
    }
    attempt_reason = false;
  }

  // Both called with `mutex` held.
  void send_locked(Pending& p) {
    int mid = 0;
    const int rc =
        mosquitto_publish(mosq, &mid, p.topic.c_str(), static_cast<int>(p.payload.size()),
                          p.payload.data(), kQos, false);
    p.mid = rc == MOSQ_ERR_SUCCESS ? mid : -1;  // on failure it is resent after the next connect
  }
  void subscribe_locked(const Sub& s) {
    int mid = 0;
    if (mosquitto_subscribe(mosq, &mid, s.topic.c_str(), kQos) != MOSQ_ERR_SUCCESS) return;
    subscribing[mid] = s.topic;
  }

  void on_connect(int rc) {
    if (rc != 0) {
      // MQTT 3.1.1 CONNACK 4 = bad user name or password, 5 = not authorised (mosquitto 2.0
      // answers 5 for both an anonymous client and a wrong password). libmosquitto drops the
      // connection and retries after the back-off; the reason is kept for the operator.
      closed_by_broker = false;
      const bool auth = rc == 4 || rc == 5;
      note_connect_error(
          auth, false,
          auth ? fmt::format("broker {}:{} refused {}: {} (check transport.username and "
                             "password_file against the "
                             "broker's password file)",
                             config.host, config.port,
                             config.username.empty() ? std::string("an anonymous client")
                                                     : "user '" + config.username + "'",
                             mosquitto_connack_string(rc))
               : fmt::format("broker {}:{} refused the connection: {}", config.host, config.port,
                             mosquitto_connack_string(rc)));
      changed.notify_all();
      return;
    }
    attempt_connected = true;
    {
      std::lock_guard lock(error_mutex);
      retry_delay_s = 0;
    }
    std::lock_guard lock(mutex);
    is_connected = true;
    ++stats.connects;
    if (closed_by_broker.exchange(false)) ++stats.takeovers;
    subscribing.clear();
    for (const Sub& s : subs) subscribe_locked(s);
    // Everything not yet acknowledged goes again: at least once across the outage.
    for (Pending& p : outbox) send_locked(p);
    changed.notify_all();
  }
  void on_disconnect(int rc) {
    if (rc == MOSQ_ERR_ERRNO) disconnect_errno = errno;
    closed_by_broker = rc == MOSQ_ERR_CONN_LOST && attempt_connected && !stopping;
    std::lock_guard lock(mutex);
    is_connected = false;
    for (Pending& p : outbox) p.mid = -1;
    changed.notify_all();
  }
  void on_publish(int mid) {
    std::lock_guard lock(mutex);
    auto it =
        std::find_if(outbox.begin(), outbox.end(), [&](const Pending& p) { return p.mid == mid; });
    if (it != outbox.end()) outbox.erase(it);
    stats.outbox_size = outbox.size();
    changed.notify_all();
  }
  void on_subscribe(int mid, int qos_count, const int* granted) {
    std::lock_guard lock(mutex);
    auto it = subscribing.find(mid);
    if (it == subscribing.end()) return;  // a SUBACK for a subscription of an earlier connection
    // One topic per SUBSCRIBE: one return code, 0x80 = failure (MQTT 3.1.1 §3.9.3).
    if (qos_count < 1 || granted == nullptr || granted[0] >= 0x80) {
      ++stats.subscriptions_refused;
      stats.last_refused_subscription = it->second;
    }
    subscribing.erase(it);
    changed.notify_all();
  }
  // libmosquitto reports a failed TLS handshake only through its log (MOSQ_LOG_ERR, "OpenSSL
  // Error[0]: ...certificate verify failed"); the connection attempt then fails and is retried.
  void on_log(int level, const char* text) {
    if (level != MOSQ_LOG_ERR || text == nullptr) return;
    const std::string_view t(text);
    if (t.find("OpenSSL") == std::string_view::npos && t.find("TLS") == std::string_view::npos)
      return;
    const bool verify = t.find("certificate verify failed") != std::string_view::npos;
    note_connect_error(
        false, true,
        fmt::format(
            "TLS with broker {}:{}: {}{}", config.host, config.port, t.substr(0, 200),
            verify ? " (the broker's certificate is not signed by transport.ca_file, or does not "
                     "name the host)"
                   : ""));
  }
  void on_message(const mosquitto_message* msg) {
    // The receive time, first: the time exchange's t2/t4 must not include decoding or the wait
    // for the next poll().
    const hal::TimePoint received =
        (config.receive_clock ? *config.receive_clock : hal::SystemClock::instance()).now();
    const std::string_view topic = msg->topic ? msg->topic : "";
    const std::string_view payload(static_cast<const char*>(msg->payload),
                                   static_cast<std::size_t>(std::max(msg->payloadlen, 0)));
    auto decoded = decode(payload);
    std::string reason;
    bool spoof = false;
    if (!decoded) {
      reason = decoded.error().message;
    } else {
      // The topic names the stream; a payload claiming another unit or kind is refused so a
      // client allowed on one topic cannot speak for another unit.
      const std::string expected =
          topic_for(config.swarm, header_of(*decoded).unit, kind_of(*decoded));
      if (topic != expected) {
        reason = fmt::format("payload is for {} but arrived on {}", expected, topic.substr(0, 128));
        spoof = true;
      }
    }
    std::lock_guard lock(mutex);
    if (!reason.empty()) {
      ++stats.rejected;
      if (spoof) ++stats.spoofed;
      stats.last_rejection = fmt::format("{}: {}", topic.substr(0, 128), reason);
      return;
    }
    if (inbox.size() >= config.inbox_capacity) {
      inbox.pop_front();
      ++stats.inbox_dropped;
    }
    header_of(*decoded).received = received;
    inbox.push_back(std::move(*decoded));
    changed.notify_all();
  }
};

namespace {
MqttTransport::Impl* impl_of(void* obj) {
  return static_cast<MqttTransport::Impl*>(obj);
}
}  // namespace

hal::Result<std::unique_ptr<MqttTransport>> MqttTransport::create(const MqttConfig& config) {
  if (!is_valid_id(config.client_id))
    return hal::make_error(
        hal::ErrorKind::invalid_argument,
        fmt::format("mqtt.client_id: '{}' is not an id ([A-Za-z0-9_-], 1-32)", config.client_id));
  if (!is_valid_id(config.swarm))
    return hal::make_error(
        hal::ErrorKind::invalid_argument,
        fmt::format("mqtt.swarm: '{}' is not an id ([A-Za-z0-9_-], 1-32)", config.swarm));
  if (config.port < 1 || config.port > 65535)
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           fmt::format("mqtt.port: {} is not a TCP port", config.port));
  if (config.host.empty())
    return hal::make_error(hal::ErrorKind::invalid_argument, "mqtt.host: empty");
  if (config.outbox_capacity == 0 || config.inbox_capacity == 0)
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           "mqtt.outbox_capacity/inbox_capacity: must be > 0");
  if (config.keepalive_s < 5)
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           "mqtt.keepalive_s: must be >= 5 (libmosquitto minimum)");

  init_library_once();
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  impl->mosq = mosquitto_new(config.client_id.c_str(), config.clean_session, impl.get());
  if (!impl->mosq) return hal::errno_error("mqtt: mosquitto_new", errno);
  mosquitto_int_option(impl->mosq, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V311);
  mosquitto_connect_callback_set(
      impl->mosq, [](mosquitto*, void* obj, int rc) { impl_of(obj)->on_connect(rc); });
  mosquitto_disconnect_callback_set(
      impl->mosq, [](mosquitto*, void* obj, int rc) { impl_of(obj)->on_disconnect(rc); });
  mosquitto_publish_callback_set(
      impl->mosq, [](mosquitto*, void* obj, int mid) { impl_of(obj)->on_publish(mid); });
  mosquitto_subscribe_callback_set(
      impl->mosq, [](mosquitto*, void* obj, int mid, int qos_count, const int* granted) {
        impl_of(obj)->on_subscribe(mid, qos_count, granted);
      });
  mosquitto_message_callback_set(impl->mosq, [](mosquitto*, void* obj, const mosquitto_message* m) {
    impl_of(obj)->on_message(m);
  });
  mosquitto_log_callback_set(impl->mosq, [](mosquitto*, void* obj, int level, const char* text) {
    impl_of(obj)->on_log(level, text);
  });
  if (!config.username.empty()) {
    const int rc =
        mosquitto_username_pw_set(impl->mosq, config.username.c_str(),
                                  config.password.empty() ? nullptr : config.password.c_str());
    if (rc != MOSQ_ERR_SUCCESS) {
      mosquitto_destroy(impl->mosq);
      return mosq_error("username_pw_set", rc);
    }
  } else if (!config.password.empty()) {
    mosquitto_destroy(impl->mosq);
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           "mqtt.username: missing: a password needs a user name");
  }
  if (auto s = configure_tls(impl->mosq, config); !s) {
    mosquitto_destroy(impl->mosq);
    return std::move(s).error();
  }
  // A refused or unresolvable first attempt is not fatal: the network thread reports it and
  // keeps retrying with back-off, the same as after a lost connection.
  errno = 0;
  const int crc =
      mosquitto_connect_async(impl->mosq, config.host.c_str(), config.port, config.keepalive_s);
  const int cerr = errno;
  if (crc == MOSQ_ERR_INVAL) {
    mosquitto_destroy(impl->mosq);
    return mosq_error(fmt::format("connect to {}:{}", config.host, config.port), crc);
  }
  // publish()/subscribe() run on the caller's thread while the network thread loops.
  mosquitto_threaded_set(impl->mosq, true);
  Impl* raw = impl.get();
  impl->network = std::thread([raw, crc, cerr] { raw->network_loop(crc, cerr); });
  return std::unique_ptr<MqttTransport>(new MqttTransport(std::move(impl)));
}

MqttTransport::MqttTransport(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

MqttTransport::~MqttTransport() {
  if (!impl_ || !impl_->mosq) return;
  {
    std::lock_guard lock(impl_->stop_mutex);
    impl_->stopping = true;
  }
  impl_->stop_cv.notify_all();
  mosquitto_disconnect(impl_->mosq);  // makes loop_forever return (state "disconnecting")
  if (impl_->network.joinable()) impl_->network.join();
  mosquitto_destroy(impl_->mosq);
}

hal::Status MqttTransport::publish(const Message& message) {
  SWARMLOC_TRY_ASSIGN(auto payload, encode(message));
  Impl& d = *impl_;
  std::lock_guard lock(d.mutex);
  const MessageKind kind = kind_of(message);
  if (kind == MessageKind::time_request || kind == MessageKind::time_reply) {
    // A time exchange is worth something only now: QoS 0, never queued or resent (a request
    // resent after an outage would only measure the outage), and refused while disconnected.
    if (!d.is_connected)
      return hal::make_error(hal::ErrorKind::disconnected,
                             fmt::format("mqtt: {}: not connected to the broker", to_string(kind)));
    const std::string topic = topic_for(d.config.swarm, header_of(message).unit, kind);
    const int rc = mosquitto_publish(d.mosq, nullptr, topic.c_str(),
                                     static_cast<int>(payload.size()), payload.data(), 0, false);
    if (rc != MOSQ_ERR_SUCCESS) return mosq_error("publish " + topic, rc);
    ++d.stats.published;
    return {};
  }
  if (d.outbox.size() >= d.config.outbox_capacity) {
    // Bounded memory during a long outage: the oldest unacknowledged message goes first
    // (counted), the receiver sees it as a gap in the sequence.
    d.outbox.pop_front();
    ++d.stats.outbox_dropped;
  }
  d.outbox.push_back(
      Impl::Pending{topic_for(d.config.swarm, header_of(message).unit, kind_of(message)),
                    std::move(payload), -1});
  if (d.is_connected) d.send_locked(d.outbox.back());
  ++d.stats.published;
  d.stats.outbox_size = d.outbox.size();
  return {};
}

hal::Status MqttTransport::subscribe(MessageKind kind, const std::string& unit, Handler handler) {
  if (!unit.empty() && !is_valid_id(unit))
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           "subscribe: '" + unit + "' is not a unit id");
  if (!handler)
    return hal::make_error(hal::ErrorKind::invalid_argument, "subscribe: empty handler");
  Impl& d = *impl_;
  std::lock_guard lock(d.mutex);
  d.subs.push_back(Impl::Sub{kind, unit, topic_for(d.config.swarm, unit.empty() ? "+" : unit, kind),
                             std::move(handler)});
  if (d.is_connected) d.subscribe_locked(d.subs.back());
  return {};
}

std::size_t MqttTransport::poll(std::chrono::milliseconds max_wait) {
  Impl& d = *impl_;
  std::deque<Message> batch;
  std::vector<Impl::Sub> subs;
  {
    std::unique_lock lock(d.mutex);
    if (d.inbox.empty() && max_wait.count() > 0)
      d.changed.wait_for(lock, max_wait, [&] { return !d.inbox.empty(); });
    batch.swap(d.inbox);
    subs = d.subs;
  }
  for (const Message& m : batch) {
    const MessageKind kind = kind_of(m);
    const std::string& unit = header_of(m).unit;
    for (const auto& s : subs)
      if (s.kind == kind && (s.unit.empty() || s.unit == unit)) s.handler(m);
  }
  std::lock_guard lock(d.mutex);
  d.stats.delivered += batch.size();
  return batch.size();
}

bool MqttTransport::connected() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->is_connected;
}

TransportStats MqttTransport::stats() const {
  TransportStats s;
  {
    std::lock_guard lock(impl_->mutex);
    s = impl_->stats;
  }
  std::lock_guard lock(impl_->error_mutex);
  s.auth_failures = impl_->auth_failures;
  s.tls_failures = impl_->tls_failures;
  s.last_connect_error = impl_->last_connect_error;
  s.connect_failures = impl_->connect_failures;
  s.retry_delay_s = impl_->retry_delay_s;
  return s;
}

bool MqttTransport::wait_connected(std::chrono::milliseconds timeout) {
  std::unique_lock lock(impl_->mutex);
  return impl_->changed.wait_for(lock, timeout,
                                 [&] { return impl_->is_connected && impl_->subscribing.empty(); });
}

bool MqttTransport::flush(std::chrono::milliseconds timeout) {
  std::unique_lock lock(impl_->mutex);
  return impl_->changed.wait_for(
      lock, timeout, [&] { return impl_->stats.connects > 0 && impl_->outbox.empty(); });
}

}  // namespace swarmloc::transport
