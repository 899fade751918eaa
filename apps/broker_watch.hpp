// `swarmloc unit` and `swarmloc base`: what to do when the broker cannot be reached or refuses
// us (docs/runtime.md, docs/security.md). The transport retries every failed attempt with its
// back-off (a broker that starts later, or is being re-keyed, is picked up without restarting
// every unit) and says why each failed; the process decides:
//   - never connected yet: each failure is logged at once with host, port and reason (then
//     again when the reason changes, and at growing intervals while it stays the same);
//     refused credentials or a failed TLS handshake stop the process at once (the configuration
//     is wrong: password file, CA, host name); any other reason stops it when
//     transport.connect_timeout_s has passed without a connection (0: wait forever);
//   - connected before: keep retrying, logging the same way (an outage is no reason to stop).
// A subscription the broker refuses (its ACL does not let us read the topic) stops the process
// either way: a unit that cannot read its schedule never fires, a base that cannot read the
// measurements estimates nothing, and neither would say why.
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <optional>
#include <string>

#include "output.hpp"
#include "swarmloc/hal/result.hpp"
#include "swarmloc/runtime/log.hpp"
#include "swarmloc/transport/mqtt.hpp"

namespace swarmloc::app {

// Why the process stops, and with which exit code (docs/runtime.md): kExitNoDevice when the
// broker was never reached, kExitFailure when it refused us.
struct BrokerStop {
  hal::Error error;
  int exit_code = kExitFailure;
};

class BrokerWatch {
 public:
  // `connect_timeout`: how long to wait for the first connection, from now (zero: forever).
  BrokerWatch(std::string component, const transport::MqttConfig& config,
              std::chrono::duration<double> connect_timeout)
      : component_(std::move(component)),
        username_(config.username),
        client_id_(config.client_id),
        broker_(fmt::format("{}:{}", config.host, config.port)),
        connect_timeout_(connect_timeout),
        started_(std::chrono::steady_clock::now()) {}

  // nullopt: carry on; an error: stop (refused or unverifiable before any connection, no
  // connection within the connect timeout, a refused subscription).
  std::optional<BrokerStop> check(const transport::MqttTransport& t, const runtime::LogSink& log) {
    const auto s = t.stats();
    const auto now = std::chrono::steady_clock::now();
    if (s.connects > connects_seen_) {
      if (!logged_.empty())
        log(runtime::LogLevel::info, component_,
            fmt::format("mqtt: connected to broker {} after {} failed attempt(s)", broker_,
                        s.connect_failures - failures_at_connect_));
      connects_seen_ = s.connects;
      failures_at_connect_ = s.connect_failures;
      logged_.clear();
    }
    if (s.takeovers > takeovers_seen_) {
      takeovers_seen_ = s.takeovers;
      // One can be a broker restarted faster than the reconnect delay; from the 2nd on (then
      // the 4th, 8th, ...) another process is connecting with this client id.
      const auto n = s.takeovers;
      if (n >= 2 && (n & (n - 1)) == 0)
        log(runtime::LogLevel::warn, component_,
            fmt::format(
                "mqtt: another client with this id took over the session: broker {} "
                "closed the connection and accepted '{}' again at once, {} times. Is "
                "a second process running with the same id{}? The two take the "
                "session from each other and each loses what arrives meanwhile",
                broker_, client_id_, n,
                username_.empty() ? std::string() : fmt::format(" (user '{}')", username_)));
    }
    if (s.subscriptions_refused > 0)
      return BrokerStop{
          hal::make_error(
              hal::ErrorKind::invalid_argument,
              fmt::format(
                  "mqtt: the broker refused the subscription to '{}'{}: its ACL must let {} read "
                  "it",
                  s.last_refused_subscription,
                  s.subscriptions_refused > 1
                      ? fmt::format(" (and {} more)", s.subscriptions_refused - 1)
                      : "",
                  username_.empty() ? std::string("this client") : "user '" + username_ + "'")),
          kExitFailure};
    if ((s.auth_failures > auth_seen_ || s.tls_failures > tls_seen_) && connects_seen_ == 0)
      return BrokerStop{hal::make_error(hal::ErrorKind::invalid_argument,
                                        fmt::format("mqtt: {}: {}",
                                                    s.last_connect_error.rfind("TLS", 0) == 0
                                                        ? "TLS failed"
                                                        : "authentication failed",
                                                    s.last_connect_error)),
                        kExitFailure};
    if (s.connect_failures > failures_seen_) {
      // Labelled by the counters since the previous failed attempt: the CONNACK or TLS callback
      // counts a refusal a moment before the network loop counts the attempt.
      const std::string what = s.tls_failures > tls_seen_     ? "TLS failed: "
                               : s.auth_failures > auth_seen_ ? "authentication failed: "
                                                              : "";
      failures_seen_ = s.connect_failures;
      auth_seen_ = s.auth_failures;
      tls_seen_ = s.tls_failures;
      // At once for a new reason; the same one again after 5 s, 10 s, 20 s, ... at most a minute
      // apart (a unit waiting for its broker all night writes a line a minute, not one a second).
      const bool changed = s.last_connect_error != logged_;
      if (changed || now - logged_at_ >= repeat_after_) {
        repeat_after_ = changed ? std::chrono::seconds(5)
                                : std::min(2 * repeat_after_, std::chrono::seconds(60));
        const auto attempts = s.connect_failures - failures_at_connect_;
        log(runtime::LogLevel::warn, component_,
            fmt::format("mqtt: {}{} ({}retrying in {} s)", what, s.last_connect_error,
                        attempts > 1 ? fmt::format("{} failed attempts, ", attempts) : "",
                        s.retry_delay_s));
        logged_ = s.last_connect_error;
        logged_at_ = now;
      }
    }
    if (connects_seen_ == 0 && connect_timeout_.count() > 0 && now - started_ >= connect_timeout_)
      return BrokerStop{
          hal::make_error(
              hal::ErrorKind::timeout,
              fmt::format("mqtt: {}; no connection within transport.connect_timeout_s = {} s{}",
                          reason(s), connect_timeout_.count(), attempts_note(s))),
          kExitNoDevice};
    return std::nullopt;
  }

  // After the run: nullopt when a connection was made, else what kept it from the broker.
  [[nodiscard]] std::optional<hal::Error> never_connected(const transport::MqttTransport& t) const {
    const auto s = t.stats();
    if (s.connects > 0) return std::nullopt;
    return hal::make_error(
        hal::ErrorKind::disconnected,
        fmt::format("mqtt: never connected during this run: {}{}", reason(s), attempts_note(s)));
  }

  [[nodiscard]] const std::string& broker() const { return broker_; }

 private:
  // The newest failure's reason, or (an attempt still pending) that the broker did not answer.
  std::string reason(const transport::TransportStats& s) const {
    return s.last_connect_error.empty()
               ? fmt::format("cannot reach broker {}: timeout: no answer", broker_)
               : s.last_connect_error;
  }
  static std::string attempts_note(const transport::TransportStats& s) {
    return s.connect_failures > 0 ? fmt::format(" ({} failed attempts)", s.connect_failures) : "";
  }

  std::string component_;
  std::string username_;  // named in the refused-subscription error (the ACL's user)
  std::string client_id_;
  std::string broker_;  // host:port
  std::chrono::duration<double> connect_timeout_;
  std::chrono::steady_clock::time_point started_;
  std::uint64_t connects_seen_ = 0, failures_seen_ = 0, failures_at_connect_ = 0;
  std::uint64_t auth_seen_ = 0, tls_seen_ = 0, takeovers_seen_ = 0;
  std::string logged_;  // the reason last logged ("" since the last connection)
  std::chrono::steady_clock::time_point logged_at_{};
  std::chrono::seconds repeat_after_{5};
};

}  // namespace swarmloc::app
