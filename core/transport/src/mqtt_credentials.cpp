// The broker-security keys of unit.yaml / base.yaml (docs/security.md): checked, paths resolved
// and the password file read here, independent of libmosquitto, so a build without the MQTT
// backend still reports a bad config the same way.
#include <fmt/format.h>

#include <cerrno>
#include <fstream>

#include "swarmloc/config/yaml_reader.hpp"
#include "swarmloc/transport/mqtt.hpp"

namespace swarmloc::transport {

namespace {

constexpr std::size_t kMaxPasswordFileBytes = 4096;

using hal::ErrorKind;

hal::Error bad(std::string_view where, std::string_view key, const std::string& why) {
  return hal::make_error(ErrorKind::invalid_argument, fmt::format("{}.{}: {}", where, key, why));
}

std::filesystem::path resolve(const std::string& file, const std::filesystem::path& config_dir) {
  const std::filesystem::path p(file);
  return p.is_absolute() || config_dir.empty() ? p : config_dir / p;
}

// Opens for reading (what libmosquitto/OpenSSL will do later on the network thread, where an
// error would only show up as a failed handshake).
hal::Status readable(std::string_view where, std::string_view key, const std::filesystem::path& p) {
  std::error_code ec;
  if (std::filesystem::is_directory(p, ec))
    return hal::make_error(
        ErrorKind::not_found,
        fmt::format("{}.{}: '{}' is a directory, not a file", where, key, p.string()));
  std::ifstream in(p);
  if (!in) {
    // The errno goes into sys_errno, so describe() names it; the kind stays not_found.
    const int e = errno;
    return hal::Error{ErrorKind::not_found, e != 0 ? e : ENOENT,
                      fmt::format("{}.{}: cannot read '{}'", where, key, p.string())};
  }
  return {};
}

}  // namespace

hal::Status check_credentials(const MqttCredentials& c, std::string_view where) {
  if (!c.password.empty() && !c.password_file.empty())
    return bad(where, "password", "give either password or password_file, not both");
  if ((!c.password.empty() || !c.password_file.empty()) && c.username.empty())
    return bad(where, "username",
               "missing: a password is sent with a user name (the unit id for units, see "
               "docs/security.md)");
  if (!c.username.empty() && !is_valid_id(c.username))
    return bad(
        where, "username",
        fmt::format(
            "'{}' is not an id (1-{} of [A-Za-z0-9_-]): the broker ACL uses it as a topic level",
            c.username.substr(0, 40), kMaxIdLength));
  if (c.tls.cert_file.empty() != c.tls.key_file.empty())
    return bad(where, c.tls.cert_file.empty() ? "cert_file" : "key_file",
               "a client certificate needs both cert_file and key_file");
  if (!c.tls.cert_file.empty() && c.tls.ca_file.empty())
    return bad(where, "ca_file",
               "missing: a client certificate is only used over TLS, which needs the CA to verify "
               "the broker");
  if (!c.tls.version.empty() && c.tls.version != "tlsv1.2" && c.tls.version != "tlsv1.3")
    return bad(where, "tls_version",
               fmt::format("'{}' unknown (tlsv1.2, tlsv1.3)", c.tls.version.substr(0, 40)));
  if (!c.tls.version.empty() && c.tls.ca_file.empty())
    return bad(where, "ca_file", "missing: tls_version is set, TLS needs ca_file");
  return {};
}

hal::Status apply_credentials(const MqttCredentials& c, const std::filesystem::path& config_dir,
                              std::string_view where, MqttConfig& out) {
  SWARMLOC_TRY(check_credentials(c, where));
  out.username = c.username;
  out.password = c.password;
  if (!c.password_file.empty()) {
    const auto p = resolve(c.password_file, config_dir);
    SWARMLOC_TRY(readable(where, "password_file", p));
    // A regular file of at most 4 KiB: /dev/zero as a password file read gigabytes.
    auto text = config::read_text_file(p, kMaxPasswordFileBytes);
    if (!text)
      return text.error().with_context(
          fmt::format("{}.password_file: cannot read '{}'", where, p.string()));
    std::string line = text->substr(0, text->find('\n'));
    while (!line.empty() && (line.back() == '\r' || line.back() == '\n')) line.pop_back();
    if (line.empty())
      return hal::make_error(
          ErrorKind::invalid_argument,
          fmt::format("{}.password_file: '{}' is empty (its first line is the password)", where,
                      p.string()));
    out.password = std::move(line);
  }
  out.tls = c.tls;
  for (auto [key, file] : {std::pair<std::string_view, std::string*>{"ca_file", &out.tls.ca_file},
                           {"cert_file", &out.tls.cert_file},
                           {"key_file", &out.tls.key_file}}) {
    if (file->empty()) continue;
    *file = resolve(*file, config_dir).string();
    SWARMLOC_TRY(readable(where, key, *file));
  }
  return {};
}

}  // namespace swarmloc::transport
