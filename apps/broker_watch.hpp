// `swarmloc unit` and `swarmloc base`: what to do when the broker refuses us (docs/security.md).
// The transport retries refused credentials and failed TLS handshakes with its back-off (a
// broker being re-keyed comes back without restarting every unit); the process decides:
//   - never connected yet: the configuration is wrong (password file, CA, host name), so stop
//     with the broker's reason instead of waiting forever;
//   - connected before: keep retrying, and log the reason when it changes (and once a minute).
// A subscription the broker refuses (its ACL does not let us read the topic) stops the process
// either way: a unit that cannot read its schedule never fires, a base that cannot read the
// measurements estimates nothing, and neither would say why.
#pragma once

#include <fmt/format.h>

#include <chrono>
#include <optional>
#include <string>

#include "swarmloc/hal/result.hpp"
#include "swarmloc/runtime/log.hpp"
#include "swarmloc/transport/mqtt.hpp"

namespace swarmloc::app {

class BrokerWatch {
 public:
  explicit BrokerWatch(std::string component, std::string username = {})
      : component_(std::move(component)), username_(std::move(username)) {}

  // nullopt: carry on; an error: stop (refused or unverifiable before any connection).
  std::optional<hal::Error> check(const transport::MqttTransport& t, const runtime::LogSink& log) {
    const auto s = t.stats();
    if (s.connects > 0) ever_connected_ = true;
    if (s.subscriptions_refused > 0)
      return hal::make_error(hal::ErrorKind::invalid_argument,
                             fmt::format("mqtt: the broker refused the subscription to '{}'{}: its ACL must let {} read it",
                                         s.last_refused_subscription,
                                         s.subscriptions_refused > 1 ? fmt::format(" (and {} more)", s.subscriptions_refused - 1) : "",
                                         username_.empty() ? std::string("this client") : "user '" + username_ + "'"));
    const bool failed = s.auth_failures > auth_seen_ || s.tls_failures > tls_seen_;
    auth_seen_ = s.auth_failures;
    tls_seen_ = s.tls_failures;
    if (!failed) return std::nullopt;
    const std::string what = s.last_connect_error.rfind("TLS", 0) == 0 ? "TLS failed" : "authentication failed";
    if (!ever_connected_)
      return hal::make_error(hal::ErrorKind::invalid_argument, fmt::format("mqtt: {}: {}", what, s.last_connect_error));
    const auto now = std::chrono::steady_clock::now();
    if (s.last_connect_error != logged_ || now - logged_at_ > std::chrono::minutes(1)) {
      log(runtime::LogLevel::warn, component_,
          fmt::format("mqtt: {} (retrying; {} auth / {} TLS failures so far): {}", what, s.auth_failures, s.tls_failures,
                      s.last_connect_error));
      logged_ = s.last_connect_error;
      logged_at_ = now;
    }
    return std::nullopt;
  }

 private:
  std::string component_;
  std::string username_;  // named in the refused-subscription error (the ACL's user)
  bool ever_connected_ = false;
  std::uint64_t auth_seen_ = 0, tls_seen_ = 0;
  std::string logged_;
  std::chrono::steady_clock::time_point logged_at_{};
};

}  // namespace swarmloc::app
