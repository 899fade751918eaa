// The broker-security keys of unit.yaml and base.yaml (docs/security.md): every mistake is
// refused naming the file, the key and (for files) the path; the password is read from its
// file and never appears in an error.
#include <sys/wait.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include "swarmloc/base/base_station.hpp"
#include "swarmloc/runtime/config.hpp"
#include "swarmloc/transport/mqtt.hpp"

using namespace swarmloc;
using transport::MqttConfig;
using transport::MqttCredentials;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/swarmloc-creds-XXXXXX";
    REQUIRE(::mkdtemp(tmpl));
    path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  fs::path write(const std::string& name, const std::string& text) const {
    fs::create_directories((path / name).parent_path());
    std::ofstream(path / name) << text;
    return path / name;
  }
};

std::string error_of(const hal::Status& s) {
  return s ? std::string() : s.error().message;
}

const char* const kUnitRest =
    "sim: {scenario: fig-3.1}\n"
    "targets: [{id: S2}]\n";

}  // namespace

TEST_CASE("check_credentials refuses inconsistent broker-security keys naming the key") {
  const auto check = [](MqttCredentials c) {
    return error_of(transport::check_credentials(c, "u.yaml: transport"));
  };
  CHECK(check({}).empty());
  CHECK(check({"S1", "", "secrets/S1", {"ca.crt", "", "", "", true}}).empty());
  CHECK_THAT(check({"S1", "pw", "secrets/S1", {}}),
             Catch::Contains("u.yaml: transport.password") && Catch::Contains("not both"));
  CHECK_THAT(check({"", "", "secrets/S1", {}}), Catch::Contains("transport.username: missing"));
  CHECK_THAT(check({"S1/#", "", "", {}}),
             Catch::Contains("transport.username") && Catch::Contains("topic level"));
  CHECK_THAT(check({"S1", "", "", {"ca.crt", "S1.crt", "", "", true}}),
             Catch::Contains("transport.key_file"));
  CHECK_THAT(check({"S1", "", "", {"ca.crt", "", "S1.key", "", true}}),
             Catch::Contains("transport.cert_file"));
  CHECK_THAT(check({"S1", "", "", {"", "S1.crt", "S1.key", "", true}}),
             Catch::Contains("transport.ca_file: missing"));
  CHECK_THAT(check({"S1", "", "", {"ca.crt", "", "", "sslv3", true}}),
             Catch::Contains("transport.tls_version: 'sslv3' unknown"));
  CHECK_THAT(check({"S1", "", "", {"", "", "", "tlsv1.3", true}}),
             Catch::Contains("transport.ca_file: missing"));
}

TEST_CASE(
    "apply_credentials reads the password file relative to the config folder and checks every TLS "
    "file") {
  TempDir d;
  d.write("secrets/S1", "s3cret-pass\r\nsecond line ignored\n");
  d.write("tls/ca.crt", "-----BEGIN CERTIFICATE-----\n");
  MqttConfig out;
  REQUIRE(transport::apply_credentials(
      {"S1", "", "secrets/S1", {"tls/ca.crt", "", "", "tlsv1.2", true}}, d.path,
      "u.yaml: transport", out));
  CHECK(out.username == "S1");
  CHECK(out.password == "s3cret-pass");
  CHECK(out.tls.ca_file == (d.path / "tls/ca.crt").string());
  CHECK(out.tls.version == "tlsv1.2");
  CHECK(out.tls.verify_hostname);

  SECTION("a missing password file is named with its key and full path") {
    const auto s = transport::apply_credentials({"S1", "", "secrets/S2", {}}, d.path,
                                                "u.yaml: transport", out);
    REQUIRE_FALSE(s);
    CHECK_THAT(s.error().message, Catch::Contains("u.yaml: transport.password_file: cannot read '" +
                                                  (d.path / "secrets/S2").string() + "'"));
    // The system's text comes from sys_errno through describe(), not from the message.
    CHECK(s.error().sys_errno == ENOENT);
    CHECK_THAT(s.error().describe(), Catch::Contains("No such file"));
    CHECK_THAT(s.error().message, !Catch::Contains("No such file"));
  }
  SECTION("an empty password file is refused") {
    d.write("secrets/empty", "\n");
    CHECK_THAT(
        error_of(transport::apply_credentials({"S1", "", "secrets/empty", {}}, d.path, "w", out)),
        Catch::Contains("w.password_file") && Catch::Contains("is empty"));
  }
  SECTION("a device or an oversized file is refused unread (/dev/zero read gigabytes)") {
    CHECK_THAT(
        error_of(transport::apply_credentials({"S1", "", "/dev/zero", {}}, d.path, "w", out)),
        Catch::Contains("w.password_file") && Catch::Contains("not a regular file"));
    d.write("secrets/huge", std::string(5000, 'p'));
    CHECK_THAT(
        error_of(transport::apply_credentials({"S1", "", "secrets/huge", {}}, d.path, "w", out)),
        Catch::Contains("w.password_file") && Catch::Contains("more than the 4 KiB"));
  }
  SECTION("a directory is not a file") {
    CHECK_THAT(error_of(transport::apply_credentials({"S1", "", "secrets", {}}, d.path, "w", out)),
               Catch::Contains("w.password_file") && Catch::Contains("is a directory"));
  }
  SECTION("a missing CA, client certificate or key is named with its key") {
    CHECK_THAT(error_of(transport::apply_credentials(
                   {"S1", "", "secrets/S1", {"tls/nope.crt", "", "", "", true}}, d.path, "w", out)),
               Catch::Contains("w.ca_file: cannot read") && Catch::Contains("tls/nope.crt"));
    CHECK_THAT(error_of(transport::apply_credentials(
                   {"S1", "", "", {"tls/ca.crt", "tls/S1.crt", "tls/S1.key", "", true}}, d.path,
                   "w", out)),
               Catch::Contains("w.cert_file: cannot read"));
    d.write("tls/S1.crt", "x");
    CHECK_THAT(error_of(transport::apply_credentials(
                   {"S1", "", "", {"tls/ca.crt", "tls/S1.crt", "tls/S1.key", "", true}}, d.path,
                   "w", out)),
               Catch::Contains("w.key_file: cannot read"));
  }
  SECTION("an absolute path is taken as it is") {
    MqttConfig o2;
    REQUIRE(transport::apply_credentials({"S1", "", (d.path / "secrets/S1").string(), {}},
                                         "/nonexistent", "w", o2));
    CHECK(o2.password == "s3cret-pass");
  }
  SECTION("no error message ever carries the password") {
    const auto e = error_of(transport::apply_credentials(
        {"S1", "s3cret-pass", "", {"tls/nope.crt", "", "", "", true}}, d.path, "w", out));
    CHECK_FALSE(e.empty());
    CHECK_THAT(e, !Catch::Contains("s3cret-pass"));
  }
}

TEST_CASE(
    "unit.yaml takes the broker-security keys under transport and refuses bad ones naming file and "
    "key") {
  auto c = runtime::parse_unit_config(
      std::string("unit: S1\n"
                  "transport: {kind: mqtt, host: broker.lab, port: 8883, username: S1,\n"
                  "  password_file: secrets/S1, ca_file: ca.crt, cert_file: S1.crt,\n"
                  "  key_file: S1.key, tls_version: tlsv1.3, verify_hostname: false}\n") +
          kUnitRest,
      "unit.yaml");
  INFO((c ? std::string() : c.error().message));
  REQUIRE(c.ok());
  CHECK(c->transport.credentials.password_file == "secrets/S1");
  CHECK(c->transport.credentials.tls.ca_file == "ca.crt");
  CHECK(c->transport.credentials.tls.cert_file == "S1.crt");
  CHECK(c->transport.credentials.tls.key_file == "S1.key");
  CHECK(c->transport.credentials.tls.version == "tlsv1.3");
  CHECK_FALSE(c->transport.credentials.tls.verify_hostname);
  const auto& cr = c->transport.credentials;
  CHECK(cr.username == "S1");
  CHECK(cr.password_file == "secrets/S1");

  auto bad = runtime::parse_unit_config(
      std::string("unit: S1\ntransport: {kind: mqtt, password_file: s}\n") + kUnitRest,
      "unit.yaml");
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("unit.yaml:2: transport.username: missing"));
  bad = runtime::parse_unit_config(
      std::string("unit: S1\ntransport: {kind: mqtt, tls_version: tlsv1.0, ca_file: c}\n") +
          kUnitRest,
      "unit.yaml");
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("unit.yaml:2: transport.tls_version"));
  bad = runtime::parse_unit_config(
      std::string("unit: S1\ntransport: {kind: mqtt, verify_hostname: maybe}\n") + kUnitRest,
      "unit.yaml");
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("transport.verify_hostname"));
  bad = runtime::parse_unit_config(
      std::string("unit: S1\ntransport: {kind: mqtt, cafile: c}\n") + kUnitRest, "unit.yaml");
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("transport.cafile: unknown key"));
}

TEST_CASE(
    "base.yaml takes the broker-security keys under transport and refuses bad ones naming file and "
    "key") {
  const std::string units = "units:\n  - {id: S1, known: true, pose: [0, 0, 0]}\n  - {id: S2}\n";
  auto c = base::parse_base_config(
      "transport: {kind: mqtt, username: base, password_file: secrets/base, ca_file: ca.crt,\n"
      "  tls_version: tlsv1.2}\n" +
          units,
      "base.yaml");
  INFO((c ? std::string() : c.error().message));
  REQUIRE(c.ok());
  CHECK(c->transport.credentials.username == "base");
  CHECK(c->transport.credentials.password_file == "secrets/base");
  CHECK(c->transport.credentials.tls.ca_file == "ca.crt");
  CHECK(c->transport.credentials.tls.version == "tlsv1.2");
  CHECK(c->transport.credentials.tls.verify_hostname);

  auto bad = base::parse_base_config(
      "transport: {kind: mqtt, username: base, password: a, password_file: b}\n" + units,
      "base.yaml");
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message,
             Catch::Contains("base.yaml:1: transport.password") && Catch::Contains("not both"));
  bad = base::parse_base_config(
      "transport: {kind: mqtt, cert_file: c.crt, ca_file: ca.crt}\n" + units, "base.yaml");
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("base.yaml:1: transport.key_file"));
  bad = base::parse_base_config("transport: {kind: mqtt, keyfile: k}\n" + units, "base.yaml");
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("base.yaml:1: transport.keyfile: unknown key"));
}

namespace {

// `scripts/mqtt-credentials ARGS` into `dir`, stdout and stderr in `out`; its exit code.
int credentials(const fs::path& dir, const std::string& args, std::string& out) {
  const std::string cmd = "/bin/bash " + std::string(SWARMLOC_SOURCE_DIR) +
                          "/scripts/mqtt-credentials --out " + dir.string() + " " + args + " 2>&1";
  out.clear();
  FILE* p = ::popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int st = ::pclose(p);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::string slurp(const fs::path& f) {
  std::ifstream in(f);
  return {std::istreambuf_iterator<char>(in), {}};
}

// The user names of a mosquitto password file, in order.
std::string users_of(const fs::path& passwd) {
  std::istringstream in(slurp(passwd));
  std::string line, users;
  while (std::getline(in, line))
    users += (users.empty() ? "" : " ") + line.substr(0, line.find(':'));
  return users;
}

bool have_tools() {
  return std::system("command -v openssl >/dev/null && command -v mosquitto_passwd >/dev/null") ==
         0;
}

}  // namespace

TEST_CASE("mqtt-credentials adds, rotates and revokes one unit and keeps every other credential") {
  if (!have_tools()) {
    WARN("openssl or mosquitto_passwd missing (scripts/install-deps): not run");
    return;
  }
  TempDir d;
  const fs::path dir = d.path / "secrets";
  std::string out;
  REQUIRE(credentials(dir, "--host localhost S1 S2", out) == 0);
  const std::string s1 = slurp(dir / "passwords/S1"), s2 = slurp(dir / "passwords/S2");
  const std::string cert = slurp(dir / "server.crt");
  CHECK(users_of(dir / "passwd") == "base S1 S2");
  // The ACL: the shipped template for swarm "default", no '+' or template left at swarm level.
  const std::string acl = slurp(dir / "acl");
  CHECK_THAT(acl, Catch::Contains("pattern write swarmloc/default/%u/measurement") &&
                      Catch::Contains("topic read swarmloc/default/+/measurement"));
  CHECK(acl.find("@SWARM@") == std::string::npos);
  CHECK(acl.find("swarmloc/+/") == std::string::npos);
  CHECK(slurp(dir / "swarm") == "default\n");

  // Adding one unit keeps the others' passwords and the server certificate.
  INFO(out);
  REQUIRE(credentials(dir, "S3", out) == 0);
  CHECK(users_of(dir / "passwd") == "base S1 S2 S3");
  CHECK(slurp(dir / "passwords/S1") == s1);
  CHECK(slurp(dir / "passwords/S2") == s2);
  CHECK(slurp(dir / "server.crt") == cert);
  CHECK_THAT(out, Catch::Contains("server certificate kept (DNS:localhost)"));

  // --rotate S3 S3 (as the red team ran it) changes S3's password only.
  const std::string s3 = slurp(dir / "passwords/S3");
  REQUIRE(credentials(dir, "--rotate S3 S3", out) == 0);
  CHECK(slurp(dir / "passwords/S3") != s3);
  CHECK(slurp(dir / "passwords/S1") == s1);
  CHECK(users_of(dir / "passwd") == "base S1 S2 S3");

  // --revoke removes one unit; the others stay.
  REQUIRE(credentials(dir, "--revoke S2", out) == 0);
  CHECK(users_of(dir / "passwd") == "base S1 S3");
  CHECK_FALSE(fs::exists(dir / "passwords/S2"));
  CHECK(slurp(dir / "passwords/S1") == s1);

  // Refused, changing nothing: an id twice, added and revoked, an unknown revoke, a new --host
  // list without --reissue-server.
  const std::string passwd = slurp(dir / "passwd");
  for (const std::string bad : {"S4 S4", "--revoke S3 S3", "--revoke S9", "--swarm lab S4",
                                "--swarm a/b", "--host other S4"}) {
    INFO(bad);
    CHECK(credentials(dir, bad, out) == 2);
    CHECK(slurp(dir / "passwd") == passwd);
    CHECK(slurp(dir / "server.crt") == cert);
  }
  CHECK_THAT(out, Catch::Contains("add --reissue-server"));
  CHECK(slurp(dir / "acl") == acl);  // the swarm stays the one of the first run
  CHECK(credentials(dir, "--swarm lab", out) == 2);
  CHECK_THAT(out, Catch::Contains("is for swarm 'default'"));
  REQUIRE(credentials(dir, "--swarm default S4", out) == 0);
  TempDir lab;
  REQUIRE(credentials(lab.path / "s", "--host localhost --swarm lab S1", out) == 0);
  CHECK_THAT(slurp(lab.path / "s/acl"),
             Catch::Contains("pattern write swarmloc/lab/%u/measurement"));
  // Asked for, the certificate is re-issued for the new names; the passwords stay.
  REQUIRE(credentials(dir, "--host other --reissue-server", out) == 0);
  CHECK(slurp(dir / "server.crt") != cert);
  CHECK_THAT(out, Catch::Contains("server certificate for DNS:other"));
  CHECK(slurp(dir / "passwords/S1") == s1);
}
