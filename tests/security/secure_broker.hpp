// Test helper: a private Mosquitto broker on free 127.0.0.1 ports started from the SHIPPED
// deploy/mosquitto/swarmloc.conf (only paths and the ports rewritten: the password listener on
// port(), the client-certificate one on cert_port()), with credentials and the ACL made by the
// shipped scripts/mqtt-credentials for swarm "sec" (from deploy/mosquitto/swarmloc.acl) in a
// temp dir: a CA, a server certificate for "localhost" only, passwords and client certificates
// for the base and units S1, S2, S3, S9 —
// and a second, unrelated CA ("rogue") that a client may wrongly trust.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <string>

namespace swarmloc::test {

class SecureBroker {
 public:
  SecureBroker();
  ~SecureBroker();
  SecureBroker(const SecureBroker&) = delete;
  SecureBroker& operator=(const SecureBroker&) = delete;

  // Empty when mosquitto, mosquitto_passwd or openssl is missing (the test then skips).
  static std::string missing_tool();
  bool start();  // true once it accepts TCP connections
  void stop();

  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] int cert_port() const { return cert_port_; }
  [[nodiscard]] std::filesystem::path client_cert(const std::string& user) const {
    return dir_ / "creds" / "clients" / (user + ".crt");
  }
  [[nodiscard]] std::filesystem::path client_key(const std::string& user) const {
    return dir_ / "creds" / "clients" / (user + ".key");
  }
  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }
  [[nodiscard]] std::filesystem::path ca_file() const { return dir_ / "creds" / "ca.crt"; }
  [[nodiscard]] std::filesystem::path rogue_ca_file() const { return dir_ / "rogue" / "ca.crt"; }
  [[nodiscard]] std::filesystem::path password_file(const std::string& user) const {
    return dir_ / "creds" / "passwords" / user;
  }
  [[nodiscard]] std::string password(const std::string& user) const;
  [[nodiscard]] std::string log() const;  // the broker's stderr
  [[nodiscard]] const std::string& setup_error() const { return error_; }

 private:
  std::filesystem::path dir_;
  std::string error_;
  int port_ = 0, cert_port_ = 0;
  pid_t pid_ = -1;
};

// A raw libmosquitto client (TLS + `user`'s password) publishing an arbitrary payload on an
// arbitrary topic at QoS 1: what a compromised unit could send, bypassing our encoder's
// topic = unit rule. `retain`: with the retain flag set.
void raw_publish(const SecureBroker& b, const std::string& user, const std::string& topic,
                 const std::string& payload, bool retain = false);

}  // namespace swarmloc::test
