// A broker that refuses a subscription: the transport counts it and names the topic
// (tests/support/refusing_broker.hpp says why the broker is not Mosquitto).
#include <catch2/catch.hpp>

#include "support/refusing_broker.hpp"
#include "swarmloc/transport/mqtt.hpp"

using namespace swarmloc::transport;
using namespace std::chrono_literals;
using swarmloc::test::RefusingBroker;

TEST_CASE("mqtt: a subscription the broker refuses (SUBACK 0x80) is counted and names its topic") {
  RefusingBroker broker;
  MqttConfig c;
  c.port = broker.port();
  c.client_id = "unit-U1";
  c.swarm = "test";
  auto t = MqttTransport::create(c);
  REQUIRE(t.ok());
  auto& mqtt = **t;
  REQUIRE(mqtt.subscribe(MessageKind::schedule, "U1", [](const Message&) {}).ok());
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (mqtt.stats().subscriptions_refused == 0 && std::chrono::steady_clock::now() < end)
    mqtt.poll(20ms);
  const auto s = mqtt.stats();
  CHECK(broker.subscribes() == 1);
  CHECK(s.connects == 1);
  CHECK(s.subscriptions_refused == 1);
  CHECK(s.last_refused_subscription == "swarmloc/test/U1/schedule");
}
