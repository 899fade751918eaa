// `swarmloc base` and `swarmloc unit` on the locked-down broker (docs/security.md): the base
// over TLS with its password accepts every legitimate measurement exactly once and drops,
// counts per reason and logs what a unit must not do; a unit whose credentials or CA are
// wrong stops with the broker's reason instead of running unconnected; a missing secret file
// is named with its key.
#include <fcntl.h>
#include <mosquitto.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "apps/process.hpp"
#include "secure_broker.hpp"
#include "swarmloc/transport/codec.hpp"
#include "swarmloc/transport/mqtt.hpp"

extern char** environ;

using namespace swarmloc::transport;
using namespace std::chrono_literals;
using swarmloc::test::Process;
using swarmloc::test::raw_publish;
using swarmloc::test::SecureBroker;
using swarmloc::test::slurp;
using swarmloc::test::spawn;
namespace fs = std::filesystem;

namespace {

#define REQUIRE_SECURE_BROKER(b)                                                         \
  if (const auto missing = SecureBroker::missing_tool(); !missing.empty()) {             \
    WARN("SKIPPED: " << missing << " not installed (scripts/install-deps installs it)"); \
    return;                                                                              \
  }                                                                                      \
  INFO((b).setup_error());                                                               \
  REQUIRE((b).start())

const std::string kBin = std::string(SWARMLOC_BINARY_DIR) + "/bin/swarmloc";

struct Finished {
  int code = -1;
  std::string out, err;
};

// Waits up to `timeout` (then kills: a process that should have stopped by itself fails the test).
Finished finish(const Process& p, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  int st = 0;
  while (::waitpid(p.pid, &st, WNOHANG) != p.pid) {
    if (std::chrono::steady_clock::now() > end) {
      ::kill(p.pid, SIGKILL);
      ::waitpid(p.pid, &st, 0);
      FAIL("process " << p.out << " still running after " << timeout.count() << " s");
    }
    std::this_thread::sleep_for(20ms);
  }
  Finished f;
  f.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  f.out = slurp(p.out);
  f.err = slurp(p.out.string() + ".err");
  return f;
}

MqttConfig client(const SecureBroker& b, const std::string& user) {
  MqttConfig c;
  c.host = "localhost";
  c.port = b.port();
  c.client_id = user;
  c.swarm = "sec";
  c.keepalive_s = 5;
  c.username = user;
  c.password = b.password(user);
  c.tls.ca_file = b.ca_file().string();
  return c;
}

std::unique_ptr<MqttTransport> make(const MqttConfig& c) {
  auto t = MqttTransport::create(c);
  REQUIRE(t.ok());
  return std::move(t).value();
}

// The base on `time: in_band` keeps swarm time on its monotonic clock; this test plays units
// that have synced to it (on this machine, the same CLOCK_MONOTONIC), so their readings are
// stamped now: the base refuses one from the future or from before its window.
double swarm_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Measurement meas(const std::string& unit, std::uint64_t seq, const std::string& target) {
  Measurement m;
  m.header = {unit, 11, seq, swarm_now() - 0.5 + 0.01 * static_cast<double>(seq)};
  m.target = target;
  m.rho = 2000.0 + static_cast<double>(seq);
  m.theta = 0.1;
  m.sigma_rho = 20.0;
  m.sigma_theta = 0.002;
  return m;
}

// A unit.yaml for `swarmloc unit` in the fig-3.1 world, secrets given relative to its folder.
fs::path unit_yaml(const SecureBroker& b, const std::string& name, const std::string& security) {
  const fs::path p = b.dir() / "cfg" / name;
  fs::create_directories(p.parent_path());
  std::ofstream(p) << "unit: S1\nswarm: sec\n"
                   << "transport: {kind: mqtt, host: localhost, port: " << b.port() << ", "
                   << security << "}\n"
                   << "sim: {scenario: fig-3.1, seed: 3}\ndetector: {particles: 500}\ntargets: "
                      "[{id: S2}, {id: S3}]\n";
  return p;
}

}  // namespace

TEST_CASE(
    "swarmloc base over TLS with a password accepts legit measurements exactly once and counts "
    "every rejection by reason") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  const fs::path cfg = b.dir() / "cfg" / "base.yaml";
  fs::create_directories(cfg.parent_path());
  // Relative secret paths: resolved against the config's folder.
  std::ofstream(cfg)
      << "swarm: sec\n"
      << "transport: {kind: mqtt, host: localhost, port: " << b.port()
      << ", username: base, password_file: ../creds/passwords/base, ca_file: ../creds/ca.crt}\n"
      << "rate_hz: 4\nschedule: {slot_s: 0.5}\n"
      << "units:\n  - {id: S1, known: true, pose: [0, 0, 0]}\n  - {id: S2, known: true, pose: "
         "[2000, 0, 3.14]}\n";
  // Stopped by SIGTERM once everything was sent (a loaded machine may start it slowly).
  auto base = spawn({kBin, "base", "--config", cfg.string(), "--duration", "60", "--json"},
                    b.dir() / "base.json");

  auto s1 = make(client(b, "S1"));
  auto s2 = make(client(b, "S2"));
  auto s9 = make(client(b, "S9"));  // a valid account, but not a unit of this base
  std::vector<Message> s1_in, s2_in;
  REQUIRE(
      s1->subscribe(MessageKind::schedule, "S1", [&](const Message& m) { s1_in.push_back(m); }));
  REQUIRE(s1->subscribe(MessageKind::pose, "S1", [&](const Message& m) { s1_in.push_back(m); }));
  for (auto k : {MessageKind::schedule, MessageKind::pose})
    REQUIRE(
        s2->subscribe(k, "S1", [&](const Message& m) { s2_in.push_back(m); }));  // eavesdropping
  REQUIRE(s1->wait_connected(3s));
  REQUIRE(s2->wait_connected(3s));
  REQUIRE(s9->wait_connected(3s));
  // The base is up once S1's schedule arrives.
  const auto up_by = std::chrono::steady_clock::now() + 10s;
  while (s1_in.empty() && std::chrono::steady_clock::now() < up_by) s1->poll(20ms);
  REQUIRE_FALSE(s1_in.empty());

  for (std::uint64_t i = 0; i < 5; ++i) {
    REQUIRE(s1->publish(meas("S1", i, "S2")));
    REQUIRE(s2->publish(meas("S2", i, "S1")));
  }
  for (std::uint64_t i = 0; i < 3; ++i)
    REQUIRE(s2->publish(meas("S1", 5 + i, "S2")));  // S1's topic: ACL drops
  for (std::uint64_t i = 0; i < 4; ++i) REQUIRE(s9->publish(meas("S9", i, "S1")));  // unknown unit
  const std::string own = "swarmloc/sec/S2/measurement";
  raw_publish(b, "S2", own, *encode(meas("S1", 20, "S2")));  // claims S1 on S2's topic: spoofed
  raw_publish(b, "S2", own, *encode(meas("S1", 21, "S2")));
  raw_publish(b, "S2", own, R"({"v": 1, "kind": "measurement", "unit": "S2"})");  // invalid
  REQUIRE(s1->flush(3s));
  REQUIRE(s2->flush(3s));
  REQUIRE(s9->flush(3s));
  // The base takes them in (and solves at 4 Hz, publishing S1's pose).
  for (const auto settle = std::chrono::steady_clock::now() + 1500ms;
       std::chrono::steady_clock::now() < settle;)
    s1->poll(50ms);
  ::kill(base.pid, SIGTERM);
  const auto r = finish(base, 15s);
  s1->poll(0ms);
  s2->poll(200ms);
  INFO(r.out << r.err.substr(0, 3000));
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["accepted"] == 10);
  CHECK(j["units"]["S1"]["accepted"] == 5);
  CHECK(j["units"]["S1"]["missing"] == 0);
  CHECK(j["units"]["S2"]["accepted"] == 5);
  CHECK(j["units"]["S2"]["missing"] == 0);
  CHECK(j["rejected"]["spoofed"] == 2);
  CHECK(j["rejected"]["invalid"] == 1);
  CHECK(j["rejected"]["unknown_unit"] == 4);
  CHECK(j["auth_failures"] == 0);
  CHECK(j["tls_failures"] == 0);
  // The log says so while it happens, naming the topic.
  CHECK_THAT(r.err, Catch::Contains("whose unit is not their topic's") &&
                        Catch::Contains("swarmloc/sec/S2/measurement"));
  CHECK_THAT(r.err, Catch::Contains("from units not in the config"));
  // S1 got its own schedule and poses; S2, asking for S1's, got nothing.
  CHECK(s2_in.empty());
  bool pose_seen = false;
  for (const auto& m : s1_in) {
    CHECK(header_of(m).unit == "S1");
    pose_seen = pose_seen || kind_of(m) == MessageKind::pose;
  }
  CHECK(pose_seen);
}

TEST_CASE(
    "swarmloc unit with a wrong password stops with the broker's reason instead of running "
    "unconnected") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  std::ofstream(b.dir() / "wrong-password") << "definitely-wrong\n";
  const auto cfg = unit_yaml(
      b, "unit.yaml", "username: S1, password_file: ../wrong-password, ca_file: ../creds/ca.crt");
  const auto t0 = std::chrono::steady_clock::now();
  auto u = spawn({kBin, "unit", "--config", cfg.string(), "--duration", "20", "-q"},
                 b.dir() / "unit.out");
  const auto r = finish(u, 15s);
  INFO(r.out << r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("authentication failed") && Catch::Contains("user 'S1'") &&
                        Catch::Contains("not authori"));
  CHECK_THAT(r.err, !Catch::Contains("definitely-wrong"));
  CHECK(std::chrono::steady_clock::now() - t0 < 12s);
}

TEST_CASE("swarmloc unit trusting the wrong CA stops with the TLS reason") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  const auto cfg =
      unit_yaml(b, "unit.yaml",
                "username: S1, password_file: ../creds/passwords/S1, ca_file: ../rogue/ca.crt");
  auto u = spawn({kBin, "unit", "--config", cfg.string(), "--duration", "20", "-q"},
                 b.dir() / "unit.out");
  const auto r = finish(u, 15s);
  INFO(r.out << r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("TLS failed") && Catch::Contains("certificate verify failed"));
}

TEST_CASE(
    "a missing password_file or ca_file stops unit and base with exit 2 naming the key and the "
    "file") {
  SecureBroker b;  // only for its temp dir and credentials: nothing connects
  if (const auto missing = SecureBroker::missing_tool(); !missing.empty()) {
    WARN("SKIPPED: " << missing << " not installed");
    return;
  }
  const auto cfg = unit_yaml(b, "unit.yaml",
                             "username: S1, password_file: nowhere/S1, ca_file: ../creds/ca.crt");
  auto r = finish(
      spawn({kBin, "unit", "--config", cfg.string(), "--duration", "5", "-q"}, b.dir() / "u.out"),
      15s);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("transport.password_file: cannot read '" +
                                    (b.dir() / "cfg/nowhere/S1").string() + "'"));
  const fs::path base_cfg = b.dir() / "cfg" / "base.yaml";
  std::ofstream(base_cfg)
      << "transport: {kind: mqtt, port: " << b.port()
      << ", username: base, password_file: ../creds/passwords/base, ca_file: /nonexistent/ca.crt}\n"
      << "units: [{id: S1, known: true, pose: [0, 0, 0]}]\n";
  r = finish(spawn({kBin, "base", "--config", base_cfg.string(), "--duration", "5", "-q"},
                   b.dir() / "b.out"),
             15s);
  CHECK(r.code == 2);
  CHECK_THAT(r.err,
             Catch::Contains("base.yaml: transport.ca_file: cannot read '/nonexistent/ca.crt'"));
}
