// Integration tests against a real Mosquitto broker started per test case on loopback.
#include <mosquitto.h>
#include <catch2/catch.hpp>

#include <map>
#include <set>
#include <thread>

#include "broker.hpp"
#include "support/unreachable_port.hpp"
#include "swarmloc/transport/mqtt.hpp"
#include "swarmloc/transport/sequence.hpp"

using namespace swarmloc::transport;
using namespace std::chrono_literals;
using swarmloc::test::Broker;

namespace {

std::unique_ptr<MqttTransport> client(const Broker& b, const std::string& id,
                                      std::size_t outbox = 1024) {
  MqttConfig c;
  c.port = b.port();
  c.client_id = id;
  c.swarm = "test";
  c.outbox_capacity = outbox;
  auto t = MqttTransport::create(c);
  REQUIRE(t.ok());
  return std::move(t).value();
}

Measurement meas(const std::string& unit, std::uint64_t seq) {
  Measurement m;
  m.header = {unit, 1, seq, 1.0 + 0.05 * static_cast<double>(seq)};
  m.target = "L1";
  m.rho = 1500.0 + static_cast<double>(seq);
  m.theta = 0.25;
  m.sigma_rho = 12.0;
  m.sigma_theta = 0.002;
  return m;
}

// Polls until `pred` holds or `timeout` passes.
template <class Pred>
bool poll_until(Transport& t, Pred pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return false;
    t.poll(20ms);
  }
  return true;
}

void raw_publish(int port, const std::string& topic, const std::string& payload) {
  mosquitto_lib_init();
  mosquitto* m = mosquitto_new("raw-injector", true, nullptr);
  REQUIRE(m);
  REQUIRE(mosquitto_connect(m, "127.0.0.1", port, 10) == MOSQ_ERR_SUCCESS);
  int mid = 0;
  REQUIRE(mosquitto_publish(m, &mid, topic.c_str(), static_cast<int>(payload.size()),
                            payload.data(), 1, false) == MOSQ_ERR_SUCCESS);
  for (int i = 0; i < 20; ++i) mosquitto_loop(m, 10, 1);
  mosquitto_disconnect(m);
  mosquitto_destroy(m);
}

}  // namespace

TEST_CASE("mqtt: a config with a bad client id or port is refused, naming the key") {
  MqttConfig c;
  c.client_id = "has space";
  CHECK_THAT(MqttTransport::create(c).error().message, Catch::Contains("mqtt.client_id"));
  c.client_id = "ok";
  c.port = 70000;
  CHECK_THAT(MqttTransport::create(c).error().message, Catch::Contains("mqtt.port"));
}

namespace {

std::unique_ptr<MqttTransport> unreachable(const std::string& host, int port,
                                           unsigned attempt_timeout_s = 10) {
  MqttConfig c;
  c.host = host;
  c.port = port;
  c.client_id = "S1";
  c.swarm = "test";
  c.attempt_timeout_s = attempt_timeout_s;
  auto t = MqttTransport::create(c);
  REQUIRE(t.ok());
  return std::move(t).value();
}

template <class Pred>
bool wait_for(Pred pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(20ms);
  }
  return true;
}

}  // namespace

TEST_CASE(
    "mqtt: a refused connection is counted with host, port and 'connection refused', and retried "
    "with a growing back-off") {
  swarmloc::test::UnreachablePort closed;
  auto t = unreachable("127.0.0.1", closed.port());
  REQUIRE(wait_for([&] { return t->stats().connect_failures >= 1; }, 1s));
  const auto first = t->stats();
  CHECK(first.last_connect_error ==
        "cannot reach broker 127.0.0.1:" + std::to_string(closed.port()) + ": connection refused");
  CHECK(first.retry_delay_s == 1);
  CHECK(first.connects == 0);
  CHECK(first.auth_failures == 0);
  CHECK(first.tls_failures == 0);
  // Attempts at 0, 1 and 3 s: the back-off doubles up to reconnect_delay_max_s (4 s).
  REQUIRE(wait_for([&] { return t->stats().connect_failures >= 3; }, 5s));
  CHECK(t->stats().retry_delay_s == 4);
  CHECK_FALSE(t->connected());
}

TEST_CASE("mqtt: a host name that does not resolve is reported as an unknown host") {
  auto t = unreachable("no-such-host.invalid", 1883);
  REQUIRE(wait_for([&] { return t->stats().connect_failures >= 1; }, 5s));
  const auto e = t->stats().last_connect_error;
  INFO(e);
  CHECK_THAT(e, Catch::StartsWith("cannot reach broker no-such-host.invalid:1883: "));
  // NXDOMAIN from a resolver; without one (an offline machine) the lookup itself fails.
  CHECK_THAT(e, Catch::Contains("unknown host 'no-such-host.invalid'") ||
                    Catch::Contains("DNS lookup of 'no-such-host.invalid' failed"));
}

TEST_CASE(
    "mqtt: a port that accepts but never answers CONNECT is a timeout after attempt_timeout_s, "
    "then retried") {
  swarmloc::test::UnreachablePort silent(true);
  auto t = unreachable("127.0.0.1", silent.port(), 1);
  std::this_thread::sleep_for(500ms);
  CHECK(t->stats().connect_failures == 0);  // still waiting for the CONNACK
  REQUIRE(wait_for([&] { return t->stats().connect_failures >= 1; }, 3s));
  CHECK(t->stats().last_connect_error ==
        "cannot reach broker 127.0.0.1:" + std::to_string(silent.port()) +
            ": timeout: no answer within 1 s");
  REQUIRE(wait_for([&] { return t->stats().connect_failures >= 2; }, 4s));
  CHECK(t->stats().connects == 0);
}

TEST_CASE("mqtt: flush() is false for a client that never connected, even with nothing published") {
  swarmloc::test::UnreachablePort closed;
  auto t = unreachable("127.0.0.1", closed.port());
  CHECK_FALSE(t->flush(300ms));
  CHECK(t->stats().outbox_size == 0);
}

TEST_CASE(
    "mqtt: flush() is false while what was published during an outage is unacknowledged, true once "
    "it is") {
  Broker broker;
  REQUIRE_BROKER(broker);
  auto s1 = client(broker, "S1");
  REQUIRE(s1->wait_connected(3s));
  broker.stop();
  REQUIRE(wait_for([&] { return !s1->connected(); }, 3s));
  REQUIRE(s1->publish(meas("S1", 0)).ok());
  CHECK_FALSE(s1->flush(300ms));
  CHECK(s1->stats().outbox_size == 1);
  // Connected before: the outage is retried (refused meanwhile) and the outbox goes after it.
  REQUIRE(wait_for([&] { return s1->stats().connect_failures >= 1; }, 3s));
  CHECK_THAT(s1->stats().last_connect_error, Catch::EndsWith(": connection refused"));
  REQUIRE(broker.start());
  CHECK(s1->flush(6s));
  CHECK(s1->stats().connects == 2);
}

TEST_CASE("mqtt: measurements from a unit reach the base on swarmloc/<swarm>/<unit>/measurement") {
  Broker broker;
  REQUIRE_BROKER(broker);
  auto base = client(broker, "base");
  std::vector<Measurement> got;
  REQUIRE(base->subscribe(MessageKind::measurement, "",
                          [&](const Message& m) { got.push_back(std::get<Measurement>(m)); })
              .ok());
  REQUIRE(base->wait_connected(3s));
  auto s1 = client(broker, "S1");
  REQUIRE(s1->wait_connected(3s));
  for (std::uint64_t i = 0; i < 5; ++i) REQUIRE(s1->publish(meas("S1", i)).ok());
  REQUIRE(s1->flush(3s));
  REQUIRE(poll_until(
      *base, [&] { return got.size() == 5; }, 3s));
  CHECK(got[4].header.seq == 4);
  CHECK(got[4].rho == 1504.0);
  CHECK(s1->stats().outbox_size == 0);
}

TEST_CASE("mqtt: an invalid payload or one spoofing another unit's topic is dropped and counted") {
  Broker broker;
  REQUIRE_BROKER(broker);
  auto base = client(broker, "base");
  int delivered = 0;
  REQUIRE(base->subscribe(MessageKind::measurement, "", [&](const Message&) { ++delivered; }).ok());
  REQUIRE(base->wait_connected(3s));
  raw_publish(broker.port(), "swarmloc/test/S1/measurement",
              "{\"v\": 1, \"kind\": \"measurement\"");
  // A well-formed S2 measurement sent on S1's topic.
  raw_publish(
      broker.port(), "swarmloc/test/S1/measurement",
      R"({"v":1,"kind":"measurement","unit":"S2","seq":0,"t":1,"target":"L1","rho":1000,"theta":0,"sigma_rho":10,"sigma_theta":0.002})");
  REQUIRE(poll_until(
      *base, [&] { return base->stats().rejected == 2; }, 3s));
  CHECK(delivered == 0);
  CHECK_THAT(base->stats().last_rejection,
             Catch::Contains("arrived on swarmloc/test/S1/measurement"));
}

TEST_CASE(
    "mqtt: broker stopped and restarted mid-run, the base sees every measurement exactly once") {
  Broker broker;
  REQUIRE_BROKER(broker);
  auto base = client(broker, "base");
  SequenceTracker tracker;
  std::map<std::string, std::set<std::uint64_t>> seen;
  REQUIRE(base->subscribe(MessageKind::measurement, "",
                          [&](const Message& m) {
                            if (is_new(tracker.observe(m))) {
                              const auto& h = header_of(m);
                              CHECK(seen[h.unit].insert(h.seq).second);
                            }
                          })
              .ok());
  REQUIRE(base->wait_connected(3s));
  const std::vector<std::string> ids{"U1", "U2", "U3"};
  std::vector<std::unique_ptr<MqttTransport>> units;
  for (const auto& id : ids) {
    units.push_back(client(broker, id));
    REQUIRE(units.back()->wait_connected(3s));
  }
  constexpr std::uint64_t kPerPhase = 20;
  auto publish_phase = [&](std::uint64_t phase) {
    for (std::uint64_t i = 0; i < kPerPhase; ++i)
      for (std::size_t u = 0; u < units.size(); ++u)
        REQUIRE(units[u]->publish(meas(ids[u], phase * kPerPhase + i)).ok());
  };
  publish_phase(0);
  for (auto& u : units) REQUIRE(u->flush(3s));
  broker.stop();
  publish_phase(1);  // broker down: queued in the outboxes
  for (auto& u : units) CHECK(u->stats().outbox_size >= kPerPhase);
  REQUIRE(broker.start());
  publish_phase(2);
  for (auto& u : units) REQUIRE(u->flush(6s));
  const std::size_t total = 3 * kPerPhase;
  const bool all = poll_until(
      *base,
      [&] {
        std::size_t n = 0;
        for (const auto& [k, v] : seen) n += v.size();
        return n == ids.size() * total;
      },
      6s);
  const auto t = tracker.totals();
  INFO("accepted " << t.accepted << " duplicates " << t.duplicates << " missing " << t.missing
                   << " base connects " << base->stats().connects);
  CHECK(t.accepted == ids.size() * total);
  CHECK(t.missing == 0);
  CHECK(base->stats().connects >= 2);
  for (const auto& id : ids)
    for (std::uint64_t q = 0; q < total; ++q)
      if (!seen[id].count(q)) UNSCOPED_INFO("missing " << id << " seq " << q);
  CHECK(all);
}

// The base is away (its session kept, clean_session false), a unit's measurements are
// acknowledged by the broker and queued for the base, and the broker is SIGKILLed 2.5 s later.
// Mosquitto keeps what it had saved: with deploy/mosquitto's autosave_interval of 1 s every
// acknowledged measurement older than that survives; with saves only at exit, none does.
TEST_CASE("mqtt: a broker killed with SIGKILL keeps what it acknowledged an autosave before") {
  constexpr std::uint64_t kSent = 50;
  for (const int autosave_s : {1, 0}) {
    DYNAMIC_SECTION("autosave_interval " << autosave_s) {
      Broker broker;
      broker.set_autosave_interval(autosave_s);
      REQUIRE_BROKER(broker);
      {
        auto base = client(broker, "base");
        REQUIRE(base->subscribe(MessageKind::measurement, "", [](const Message&) {}).ok());
        REQUIRE(base->wait_connected(3s));
        for (int i = 0; i < 15; ++i) base->poll(20ms);  // its SUBACK in: the session holds it
      }
      auto unit = client(broker, "U1");
      REQUIRE(unit->wait_connected(3s));
      for (std::uint64_t i = 0; i < kSent; ++i) REQUIRE(unit->publish(meas("U1", i)).ok());
      REQUIRE(unit->flush(3s));  // every one acknowledged (PUBACK) by the broker
      std::this_thread::sleep_for(2500ms);
      broker.kill();
      REQUIRE(broker.start());
      auto base = client(broker, "base");
      std::set<std::uint64_t> got;
      REQUIRE(base->subscribe(MessageKind::measurement, "",
                              [&](const Message& m) { got.insert(header_of(m).seq); })
                  .ok());
      REQUIRE(base->wait_connected(3s));
      poll_until(
          *base, [&] { return got.size() == kSent; }, 3s);
      if (autosave_s == 1)
        CHECK(got.size() == kSent);
      else
        CHECK(got.empty());  // the crash took every queued message: what autosave prevents
    }
  }
}

TEST_CASE("mqtt: a long outage overflows the bounded outbox, the loss shows as a gap") {
  Broker broker;
  REQUIRE_BROKER(broker);
  auto base = client(broker, "base");
  SequenceTracker tracker;
  REQUIRE(
      base->subscribe(MessageKind::measurement, "", [&](const Message& m) { tracker.observe(m); })
          .ok());
  REQUIRE(base->wait_connected(3s));
  auto s1 = client(broker, "S1", 5);
  REQUIRE(s1->wait_connected(3s));
  REQUIRE(s1->publish(meas("S1", 0)).ok());
  REQUIRE(s1->flush(3s));
  broker.stop();
  // Messages handed to libmosquitto before it notices the outage are kept and resent by it
  // too; wait until the client knows, so all ten go only to the bounded outbox.
  REQUIRE(poll_until(
      *s1, [&] { return !s1->connected(); }, 3s));
  for (std::uint64_t i = 1; i <= 10; ++i) REQUIRE(s1->publish(meas("S1", i)).ok());
  CHECK(s1->stats().outbox_dropped == 5);
  CHECK(s1->stats().outbox_size == 5);
  REQUIRE(broker.start());
  REQUIRE(s1->flush(6s));
  const bool all = poll_until(
      *base, [&] { return tracker.totals().accepted == 6; }, 6s);
  INFO("accepted " << tracker.totals().accepted << ", base connects " << base->stats().connects
                   << ", s1 connects " << s1->stats().connects << ", s1 outbox "
                   << s1->stats().outbox_size);
  REQUIRE(all);
  const auto s = tracker.stats("S1", MessageKind::measurement);
  CHECK(s.missing == 5);  // seq 1..5 were dropped by the outbox
  CHECK(s.next_expected == 11);
}
