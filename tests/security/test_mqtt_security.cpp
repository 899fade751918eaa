// The shipped broker lock-down (deploy/mosquitto, docs/security.md) against the cases of the
// threat model: who may connect (password, TLS with a verified broker certificate and host
// name) and what an authenticated unit may do (ACL: its own measurement topic out, its own
// pose and schedule in). The base side also refuses a payload whose unit is not its topic's.
#include <mosquitto.h>
#include <catch2/catch.hpp>

#include <thread>

#include "secure_broker.hpp"
#include "swarmloc/transport/codec.hpp"
#include "swarmloc/transport/mqtt.hpp"
#include "swarmloc/transport/sequence.hpp"

using namespace swarmloc::transport;
using namespace std::chrono_literals;
using swarmloc::test::raw_publish;
using swarmloc::test::SecureBroker;

namespace {

#define REQUIRE_SECURE_BROKER(b)                                                         \
  if (const auto missing = SecureBroker::missing_tool(); !missing.empty()) {             \
    WARN("SKIPPED: " << missing << " not installed (scripts/install-deps installs it)"); \
    return;                                                                              \
  }                                                                                      \
  INFO((b).setup_error());                                                               \
  REQUIRE((b).start())

const char* const kSwarm = "sec";

MqttConfig config_for(const SecureBroker& b, const std::string& user,
                      const std::string& client_id = "") {
  MqttConfig c;
  c.host = "localhost";  // the name the server certificate carries
  c.port = b.port();
  c.client_id = client_id.empty() ? (user.empty() ? "anon" : user) : client_id;
  c.swarm = kSwarm;
  c.keepalive_s = 5;
  c.reconnect_delay_s = 1;
  c.reconnect_delay_max_s = 1;
  if (!user.empty()) {
    c.username = user;
    c.password = b.password(user);
  }
  c.tls.ca_file = b.ca_file().string();
  return c;
}

std::unique_ptr<MqttTransport> make(const MqttConfig& c) {
  auto t = MqttTransport::create(c);
  INFO((t ? std::string() : t.error().describe()));
  REQUIRE(t.ok());
  return std::move(t).value();
}

template <class Pred>
bool wait_for(Pred pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

template <class Pred>
bool poll_until(Transport& t, Pred pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return false;
    t.poll(20ms);
  }
  return true;
}

Measurement meas(const std::string& unit, std::uint64_t seq, const std::string& target = "L1") {
  Measurement m;
  m.header = {unit, 7, seq, 1.0 + 0.05 * static_cast<double>(seq)};
  m.target = target;
  m.rho = 1500.0 + static_cast<double>(seq);
  m.theta = 0.25;
  m.sigma_rho = 12.0;
  m.sigma_theta = 0.002;
  return m;
}

// The base, connected, collecting every unit's measurements into `got`.
std::unique_ptr<MqttTransport> measurement_sink(const SecureBroker& b,
                                                std::vector<Measurement>& got) {
  auto base = make(config_for(b, "base"));
  REQUIRE(base->subscribe(MessageKind::measurement, "",
                          [&got](const Message& m) { got.push_back(std::get<Measurement>(m)); }));
  REQUIRE(base->wait_connected(3s));
  return base;
}

PoseEstimate pose(const std::string& unit, std::uint64_t seq) {
  PoseEstimate p;
  p.header = {unit, 3, seq, 2.0};
  p.x = 100;
  p.y = 200;
  p.phi = 0.5;
  p.cov = {1, 0, 0, 0, 1, 0, 0, 0, 0.01};
  return p;
}

Schedule schedule(const std::string& unit, std::uint64_t seq) {
  Schedule s;
  s.header = {unit, 3, seq, 2.0};
  s.slots = {{"", 2.0, 2.5}};
  return s;
}

}  // namespace

TEST_CASE(
    "an anonymous client is refused by the shipped broker, counted as an auth failure with the "
    "reason") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  auto t = make(config_for(b, ""));
  REQUIRE(wait_for([&] { return t->stats().auth_failures > 0; }, 3s));
  CHECK_FALSE(t->connected());
  CHECK(t->stats().connects == 0);
  CHECK_THAT(t->stats().last_connect_error,
             Catch::Contains("anonymous") && Catch::Contains("not authori"));
}

TEST_CASE("a wrong password is refused and the error names the user but never the password") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  auto c = config_for(b, "S1");
  c.password = "not-the-password-of-S1";
  auto t = make(c);
  REQUIRE(wait_for([&] { return t->stats().auth_failures > 0; }, 3s));
  CHECK_FALSE(t->connected());
  const auto e = t->stats().last_connect_error;
  CHECK_THAT(e, Catch::Contains("user 'S1'") && Catch::Contains("password_file"));
  CHECK_THAT(e, !Catch::Contains("not-the-password-of-S1"));
  // Another unit's (valid) password is no better: the broker checks the pair.
  c.password = b.password("S2");
  auto t2 = make(c);
  REQUIRE(wait_for([&] { return t2->stats().auth_failures > 0; }, 3s));
  CHECK(t2->stats().connects == 0);
}

TEST_CASE("an auth refusal is retried with back-off and every refusal is counted") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  auto c = config_for(b, "S1");
  c.password = "wrong";
  auto t = make(c);
  // reconnect_delay 1 s: a second refusal arrives within ~1-2 s, so a broker whose password
  // file is fixed (SIGHUP) is picked up without restarting the unit.
  REQUIRE(wait_for([&] { return t->stats().auth_failures >= 2; }, 4s));
  CHECK_FALSE(t->connected());
}

TEST_CASE("a client that trusts another CA fails TLS verification and never connects") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  auto c = config_for(b, "S1");
  c.tls.ca_file = b.rogue_ca_file().string();
  auto t = make(c);
  REQUIRE(wait_for([&] { return t->stats().tls_failures > 0; }, 3s));
  CHECK_THAT(t->stats().last_connect_error,
             Catch::Contains("certificate verify failed") && Catch::Contains("ca_file"));
  std::this_thread::sleep_for(300ms);
  CHECK(t->stats().connects == 0);
  CHECK(t->stats().auth_failures == 0);  // it never got as far as sending the password
  // ... and keeps retrying (the loop did not die on the TLS error): a second failure follows.
  CHECK(wait_for([&] { return t->stats().tls_failures >= 2; }, 4s));
}

TEST_CASE("a client without TLS gets nowhere: the shipped broker has no plaintext listener") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  auto c = config_for(b, "S1");
  c.tls = {};
  auto t = make(c);
  std::this_thread::sleep_for(800ms);
  CHECK_FALSE(t->connected());
  CHECK(t->stats().connects == 0);
}

TEST_CASE(
    "the broker host name is verified: its certificate names localhost so 127.0.0.1 fails unless "
    "told not to check") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  auto c = config_for(b, "S1");
  c.host = "127.0.0.1";
  auto t = make(c);
  REQUIRE(wait_for([&] { return t->stats().tls_failures > 0; }, 3s));
  CHECK(t->stats().connects == 0);
  c.tls.verify_hostname = false;
  c.client_id = "S1b";
  auto loose = make(c);
  CHECK(loose->wait_connected(3s));
  // Correct name, correct CA, correct password: in.
  auto good = make(config_for(b, "S1"));
  CHECK(good->wait_connected(3s));
  CHECK(good->stats().auth_failures == 0);
  CHECK(good->stats().tls_failures == 0);
}

TEST_CASE(
    "ACL: a unit publishing on another unit's measurement topic is not delivered while its own "
    "arrive exactly once") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  std::vector<Measurement> got;
  auto base = measurement_sink(b, got);
  auto s1 = make(config_for(b, "S1"));
  auto s2 = make(config_for(b, "S2"));
  REQUIRE(s1->wait_connected(3s));
  REQUIRE(s2->wait_connected(3s));
  for (std::uint64_t i = 0; i < 10; ++i) {
    REQUIRE(s1->publish(meas("S1", i, "S2")));
    REQUIRE(s2->publish(meas("S2", i, "S1")));
    // S2 forging S1's stream: same epoch, seq numbers S1 has not used yet, other values.
    auto forged = meas("S1", 100 + i, "S3");
    forged.rho = 999.0;
    REQUIRE(s2->publish(forged));
  }
  // The broker acknowledges the denied publishes too (MQTT 3.1.1 has no PUBACK failure code):
  // the forger cannot even tell it was dropped.
  REQUIRE(s1->flush(3s));
  REQUIRE(s2->flush(3s));
  REQUIRE(poll_until(
      *base, [&] { return got.size() >= 20; }, 3s));
  base->poll(300ms);  // anything late would show up now
  SequenceTracker tracker;
  std::map<std::string, int> per_unit;
  for (const auto& m : got) {
    CHECK(is_new(tracker.observe(MessageKind::measurement, m.header)));
    CHECK(m.rho != 999.0);
    ++per_unit[m.header.unit];
  }
  CHECK(got.size() == 20);
  CHECK(per_unit["S1"] == 10);
  CHECK(per_unit["S2"] == 10);
  CHECK(tracker.stats("S1", MessageKind::measurement).missing == 0);
  CHECK(tracker.stats("S1", MessageKind::measurement).next_expected == 10);
  CHECK(base->stats().rejected == 0);
}

TEST_CASE("ACL: a unit reads only its own pose and schedule and no unit's measurements") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  auto s2 = make(config_for(b, "S2"));
  std::vector<Message> got;
  // S2 asks for everyone's poses, schedules and measurements; the broker grants the
  // subscription (mosquitto 2.0 filters at delivery), so the test is what arrives.
  for (auto k : {MessageKind::pose, MessageKind::schedule, MessageKind::measurement})
    REQUIRE(s2->subscribe(k, "", [&](const Message& m) { got.push_back(m); }));
  REQUIRE(s2->subscribe(MessageKind::pose, "S1", [&](const Message& m) { got.push_back(m); }));
  REQUIRE(s2->wait_connected(3s));
  auto base = make(config_for(b, "base"));
  auto s1 = make(config_for(b, "S1"));
  REQUIRE(base->wait_connected(3s));
  REQUIRE(s1->wait_connected(3s));
  for (std::uint64_t i = 0; i < 3; ++i) {
    REQUIRE(base->publish(pose("S1", 2 * i)));
    REQUIRE(base->publish(pose("S2", 2 * i + 1)));
    REQUIRE(base->publish(schedule("S1", 2 * i)));
    REQUIRE(base->publish(schedule("S2", 2 * i + 1)));
    REQUIRE(s1->publish(meas("S1", i, "S2")));
  }
  REQUIRE(base->flush(3s));
  REQUIRE(s1->flush(3s));
  REQUIRE(poll_until(
      *s2, [&] { return got.size() >= 6; }, 3s));
  s2->poll(300ms);
  int poses = 0, schedules = 0;
  for (const auto& m : got) {
    CHECK(header_of(m).unit == "S2");
    CHECK(kind_of(m) != MessageKind::measurement);
    poses += kind_of(m) == MessageKind::pose;
    schedules += kind_of(m) == MessageKind::schedule;
  }
  CHECK(poses == 3);
  CHECK(schedules == 3);
}

TEST_CASE("ACL: a unit cannot write poses or schedules - not even its own") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  auto s1 = make(config_for(b, "S1"));
  std::vector<Message> got;
  REQUIRE(s1->subscribe(MessageKind::pose, "S1", [&](const Message& m) { got.push_back(m); }));
  REQUIRE(s1->subscribe(MessageKind::schedule, "S1", [&](const Message& m) { got.push_back(m); }));
  REQUIRE(s1->wait_connected(3s));
  auto s2 = make(config_for(b, "S2"));
  REQUIRE(s2->wait_connected(3s));
  // S2 tries to move S1 (pose) and to make it fire at will (schedule); S1 itself tries too.
  REQUIRE(s2->publish(pose("S1", 0)));
  REQUIRE(s2->publish(schedule("S1", 0)));
  REQUIRE(s1->publish(pose("S1", 1)));
  REQUIRE(s2->flush(3s));
  REQUIRE(s1->flush(3s));
  s1->poll(500ms);
  CHECK(got.empty());
  // The base may.
  auto base = make(config_for(b, "base"));
  REQUIRE(base->wait_connected(3s));
  REQUIRE(base->publish(pose("S1", 5)));
  REQUIRE(poll_until(
      *s1, [&] { return got.size() == 1; }, 3s));
}

TEST_CASE(
    "a payload claiming unit S1 on S2's own topic passes the ACL but the base drops and counts it "
    "as spoofed") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  std::vector<Measurement> got;
  auto base = measurement_sink(b, got);
  auto payload = encode(meas("S1", 0, "S3"));
  REQUIRE(payload.ok());
  raw_publish(b, "S2", std::string("swarmloc/") + kSwarm + "/S2/measurement", *payload);
  auto legit = encode(meas("S2", 0, "S3"));
  REQUIRE(legit.ok());
  raw_publish(b, "S2", std::string("swarmloc/") + kSwarm + "/S2/measurement", *legit);
  REQUIRE(poll_until(
      *base, [&] { return got.size() == 1; }, 3s));
  REQUIRE(wait_for([&] { return base->stats().rejected == 1; }, 1s));
  CHECK(got[0].header.unit == "S2");
  CHECK(base->stats().spoofed == 1);
  CHECK_THAT(base->stats().last_rejection,
             Catch::Contains("S1/measurement") && Catch::Contains("arrived on swarmloc/sec/S2"));
  // A client id is no identity: the broker forces it to the user name (use_username_as_clientid),
  // so S2 connecting as client "S1" does not take over S1's session.
  auto s1 = make(config_for(b, "S1"));
  REQUIRE(s1->wait_connected(3s));
  auto impostor = make(config_for(b, "S2", "S1"));
  REQUIRE(impostor->wait_connected(3s));
  std::this_thread::sleep_for(300ms);
  CHECK(s1->connected());
  CHECK(s1->stats().connects == 1);
}

TEST_CASE("a retained message is refused by the broker and never replays into a new base") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  auto payload = encode(meas("S1", 0, "S2"));
  REQUIRE(payload.ok());
  const std::string topic = std::string("swarmloc/") + kSwarm + "/S1/measurement";
  raw_publish(b, "S1", topic, *payload, /*retain=*/true);
  // A base started afterwards would get a stored retained message at once on subscribing.
  std::vector<Measurement> got;
  auto base = measurement_sink(b, got);
  (void)poll_until(
      *base, [&] { return !got.empty(); }, 1s);
  CHECK(got.empty());
  // The same message without the retain flag goes through: only retaining is refused.
  raw_publish(b, "S1", topic, *payload);
  REQUIRE(poll_until(
      *base, [&] { return got.size() == 1; }, 3s));
}

TEST_CASE("ACL: time sync - a unit asks only as itself, and only the base can answer it") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  auto base = make(config_for(b, "base"));
  std::vector<TimeRequest> asked;
  REQUIRE(base->subscribe(MessageKind::time_request, "",
                          [&](const Message& m) { asked.push_back(std::get<TimeRequest>(m)); }));
  auto s1 = make(config_for(b, "S1"));
  std::vector<TimeReply> answered;
  REQUIRE(s1->subscribe(MessageKind::time_reply, "S1",
                        [&](const Message& m) { answered.push_back(std::get<TimeReply>(m)); }));
  auto s2 = make(config_for(b, "S2"));
  std::vector<Message> overheard;
  REQUIRE(s2->subscribe(MessageKind::time_reply, "S1",
                        [&](const Message& m) { overheard.push_back(m); }));
  REQUIRE(base->wait_connected(3s));
  REQUIRE(s1->wait_connected(3s));
  REQUIRE(s2->wait_connected(3s));
  REQUIRE(s1->publish(TimeRequest{{"S1", 1, 0, 0.0}, {}}));
  REQUIRE(s2->publish(TimeRequest{{"S1", 1, 1, 0.0}, {}}));  // S2 asking as S1: the ACL drops it
  REQUIRE(s2->publish(
      TimeReply{{"S1", 66, 0, 10.0}, 1, 0, 9.0}));  // S2 answering for the base: dropped
  REQUIRE(s1->flush(3s));
  REQUIRE(s2->flush(3s));
  REQUIRE(poll_until(
      *base, [&] { return !asked.empty(); }, 3s));
  base->poll(300ms);
  REQUIRE(asked.size() == 1);
  CHECK(asked[0].header.seq == 0);
  CHECK(asked[0].header.received != swarmloc::hal::TimePoint{});  // stamped on the network thread
  REQUIRE(base->publish(TimeReply{{"S1", 77, 0, 20.0}, 1, 0, 19.5}));
  REQUIRE(poll_until(
      *s1, [&] { return !answered.empty(); }, 3s));
  s1->poll(300ms);
  REQUIRE(answered.size() == 1);
  CHECK(answered[0].header.epoch == 77);  // the base's, not S2's forged 66
  s2->poll(300ms);
  CHECK(overheard.empty());
}

TEST_CASE(
    "client certificates: on the certificate listener the certificate is the identity, so S2's "
    "certificate with S1's password acts as S2, and no certificate gets nowhere") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  std::vector<Measurement> got;
  auto base = measurement_sink(b, got);
  // S2's certificate and key, but S1's user name and password.
  auto c = config_for(b, "S1", "S1-impostor");
  c.port = b.cert_port();
  c.tls.cert_file = b.client_cert("S2").string();
  c.tls.key_file = b.client_key("S2").string();
  auto impostor = make(c);
  REQUIRE(impostor->wait_connected(3s));
  auto forged = meas("S1", 0, "S3");
  forged.rho = 999.0;
  REQUIRE(impostor->publish(forged));  // on S1's topic: S2 may not write it
  // Its publish on S2's topic is delivered: the session is S2's.
  REQUIRE(impostor->publish(meas("S2", 0, "S3")));
  REQUIRE(impostor->flush(3s));
  REQUIRE(poll_until(
      *base, [&] { return !got.empty(); }, 3s));
  base->poll(300ms);
  REQUIRE(got.size() == 1);
  CHECK(got[0].header.unit == "S2");
  CHECK(got[0].rho != 999.0);
  // S1's own certificate is S1.
  auto s1c = config_for(b, "", "S1-cert");
  s1c.port = b.cert_port();
  s1c.tls.cert_file = b.client_cert("S1").string();
  s1c.tls.key_file = b.client_key("S1").string();
  auto s1 = make(s1c);
  REQUIRE(s1->wait_connected(3s));
  REQUIRE(s1->publish(meas("S1", 0, "S3")));
  REQUIRE(poll_until(
      *base, [&] { return got.size() == 2; }, 3s));
  CHECK(got[1].header.unit == "S1");
  // Without a certificate the certificate listener refuses the handshake, even with the right
  // password.
  auto bare = config_for(b, "S1", "S1-bare");
  bare.port = b.cert_port();
  auto none = make(bare);
  REQUIRE(wait_for([&] { return none->stats().connect_failures >= 1; }, 5s));
  CHECK(none->stats().connects == 0);
}

TEST_CASE(
    "ACL: the swarm is fixed by the credentials, so a unit cannot write or read another swarm's "
    "topics") {
  SecureBroker b;
  REQUIRE_SECURE_BROKER(b);
  // The base and S1 both configured for swarm "other"; the broker's credentials are for "sec".
  // (One client per user at a time: the broker forces the client id to the user name.)
  auto other_base_c = config_for(b, "base");
  other_base_c.swarm = "other";
  auto other_base = make(other_base_c);
  std::vector<Message> got;
  REQUIRE(other_base->subscribe(MessageKind::measurement, "",
                                [&](const Message& m) { got.push_back(m); }));
  REQUIRE(other_base->wait_connected(3s));
  auto s1c = config_for(b, "S1");
  s1c.swarm = "other";
  auto s1_other = make(s1c);
  REQUIRE(s1_other->wait_connected(3s));
  for (std::uint64_t i = 0; i < 5; ++i)
    REQUIRE(s1_other->publish(meas("S1", i, "S2")));  // swarmloc/other/S1/measurement
  REQUIRE(s1_other->flush(3s));
  other_base->poll(500ms);
  CHECK(got.empty());  // with a '+' swarm level in the ACL, all 5 arrived
  CHECK(other_base->stats().connects == 1);
  other_base.reset();
  s1_other.reset();
  // The same users in their own swarm: delivered.
  std::vector<Measurement> sec;
  auto base = measurement_sink(b, sec);
  auto s1 = make(config_for(b, "S1"));
  REQUIRE(s1->wait_connected(3s));
  for (std::uint64_t i = 0; i < 5; ++i) REQUIRE(s1->publish(meas("S1", i, "S2")));
  REQUIRE(poll_until(
      *base, [&] { return sec.size() == 5; }, 3s));
}

// A broker restarted under a connected unit (TLS, password) is an outage, not a refusal: the
// unit's attempts while it is down fail to reach it ("connection refused"), none is counted as
// an authentication or TLS failure (which would stop a unit that never connected, and label the
// log line "authentication failed"), and it reconnects.
TEST_CASE("a broker restart under a TLS unit is counted as an outage, never as an auth failure") {
  SecureBroker broker;
  REQUIRE_SECURE_BROKER(broker);
  auto unit = make(config_for(broker, "S1"));
  REQUIRE(unit->wait_connected(3s));
  broker.stop();
  REQUIRE(wait_for([&] { return !unit->connected(); }, 5s));
  std::this_thread::sleep_for(2500ms);  // reconnect attempts while it is down
  INFO("while down: " << unit->stats().connect_failures << " failed attempts, "
                      << unit->stats().last_connect_error);
  REQUIRE(broker.start());
  REQUIRE(wait_for([&] { return unit->stats().connects >= 2; }, 8s));
  const auto s = unit->stats();
  INFO("last_connect_error: " << s.last_connect_error << "; broker log: " << broker.log());
  CHECK(s.auth_failures == 0);
  CHECK(s.tls_failures == 0);
  CHECK(s.last_connect_error.find("refused user") == std::string::npos);
  CHECK(s.last_connect_error.find("cannot reach broker") != std::string::npos);
}
