// The `transport:` section of unit.yaml and base.yaml, one struct for both, parsed and
// checked once (docs/runtime.md "Deploying over MQTT", docs/security.md for the TLS keys):
//
//   transport: {kind: mqtt, host: 127.0.0.1, port: 1883, connect_timeout_s: 30,
//               username: S1, password_file: secrets/S1, ca_file: ca.crt,
//               cert_file: S1.crt, key_file: S1.key, tls_version: tlsv1.2, verify_hostname: true}
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "swarmloc/config/yaml_reader.hpp"
#include "swarmloc/hal/result.hpp"
#include "swarmloc/transport/mqtt.hpp"

namespace swarmloc::transport {

// in_process: the simulator's bus (`swarmloc sim`); mqtt: a broker between processes.
enum class TransportKind : std::uint8_t { in_process, mqtt };

inline constexpr config::Name<TransportKind> kTransportKinds[] = {
    {"in_process", TransportKind::in_process}, {"mqtt", TransportKind::mqtt}};
std::string_view to_string(TransportKind kind) noexcept;

struct TransportConfig {
  TransportKind kind = TransportKind::in_process;
  std::string host = "127.0.0.1";
  int port = 1883;
  // username, password, password_file and the TLS files; relative paths are relative to the
  // config file's folder and read when the process connects (apply), so a missing file is
  // named with its key then.
  MqttCredentials credentials;
  // No first connection within this long stops `swarmloc unit` / `swarmloc base` (0: waits
  // forever); once connected they retry through any outage.
  double connect_timeout_s = 30;

  // Errors read "<source>: transport.<key>: why".
  [[nodiscard]] hal::Status validate(std::string_view source) const;
  // host, port and the credentials (files read, paths resolved against `config_dir`) into `out`.
  [[nodiscard]] hal::Status apply(const std::filesystem::path& config_dir, std::string_view source,
                                  MqttConfig& out) const;
};

// Reads `transport:` of a config's top level (absent: the defaults); unknown keys and wrong
// types fail naming file, line and key. validate() is the caller's, after the whole file.
[[nodiscard]] TransportConfig parse_transport(const config::Section& root);

}  // namespace swarmloc::transport
