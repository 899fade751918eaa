#include "swarmloc/transport/config.hpp"

#include <fmt/format.h>

#include <cmath>

namespace swarmloc::transport {

std::string_view to_string(TransportKind kind) noexcept {
  return config::name_of(kTransportKinds, kind);
}

hal::Status TransportConfig::validate(std::string_view source) const {
  auto bad = [&](std::string_view key, std::string_view why) {
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           fmt::format("{}: transport.{}: {}", source, key, why));
  };
  if (port < 1 || port > 65535) return bad("port", "must be in 1..65535");
  if (!(connect_timeout_s >= 0 && std::isfinite(connect_timeout_s)))
    return bad("connect_timeout_s",
               "must be >= 0 (seconds without a first connection; 0 = wait forever)");
  return check_credentials(credentials, fmt::format("{}: transport", source));
}

hal::Status TransportConfig::apply(const std::filesystem::path& config_dir, std::string_view source,
                                   MqttConfig& out) const {
  out.host = host;
  out.port = port;
  return apply_credentials(credentials, config_dir, fmt::format("{}: transport", source), out);
}

TransportConfig parse_transport(const config::Section& root) {
  const auto s = root.section("transport", {"kind", "host", "port", "connect_timeout_s", "username",
                                            "password", "password_file", "ca_file", "cert_file",
                                            "key_file", "tls_version", "verify_hostname"});
  TransportConfig t;
  s.get("kind", t.kind, kTransportKinds);
  s.get("host", t.host);
  s.get("port", t.port);
  s.get("connect_timeout_s", t.connect_timeout_s);
  auto& c = t.credentials;
  s.get("username", c.username);
  s.get("password", c.password);
  s.get("password_file", c.password_file);
  s.get("ca_file", c.tls.ca_file);
  s.get("cert_file", c.tls.cert_file);
  s.get("key_file", c.tls.key_file);
  s.get("tls_version", c.tls.version);
  s.get("verify_hostname", c.tls.verify_hostname);
  return t;
}

}  // namespace swarmloc::transport
