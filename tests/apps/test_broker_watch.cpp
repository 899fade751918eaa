// BrokerWatch (apps/broker_watch.hpp), what `swarmloc unit` and `swarmloc base` log about their
// broker connection, against a real Mosquitto broker: a session taken over by another client
// with the same id, and a broker restart.
#include <catch2/catch.hpp>

#include <algorithm>
#include <string>
#include <thread>
#include <vector>

#include "broker.hpp"
#include "broker_watch.hpp"
#include "swarmloc/transport/mqtt.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;
using swarmloc::test::Broker;

namespace {

transport::MqttConfig config_for(const Broker& b, const std::string& id) {
  transport::MqttConfig c;
  c.port = b.port();
  c.client_id = id;
  c.swarm = "test";
  c.reconnect_delay_s = 1;
  c.reconnect_delay_max_s = 1;
  return c;
}

std::unique_ptr<transport::MqttTransport> make(const transport::MqttConfig& c) {
  auto t = transport::MqttTransport::create(c);
  REQUIRE(t.ok());
  return std::move(t).value();
}

// A watched client: its transport, its watch, and every line it logged.
struct Watched {
  std::unique_ptr<transport::MqttTransport> t;
  app::BrokerWatch watch;
  std::vector<std::string> lines;
  Watched(const transport::MqttConfig& c)
      : t(make(c)), watch("unit", c, std::chrono::duration<double>(0)) {}
  void check() {
    const auto stop =
        watch.check(*t, [this](auto, auto, std::string_view m) { lines.emplace_back(m); });
    REQUIRE_FALSE(stop.has_value());
  }
  [[nodiscard]] long count(std::string_view what) const {
    return std::count_if(lines.begin(), lines.end(),
                         [&](const std::string& l) { return l.find(what) != l.npos; });
  }
};

}  // namespace

TEST_CASE(
    "two clients with one id take the session from each other: both count the takeovers and "
    "say so") {
  Broker b;
  REQUIRE_BROKER(b);
  Watched one(config_for(b, "unit-S1"));
  REQUIRE(one.t->wait_connected(3s));
  Watched two(config_for(b, "unit-S1"));
  const auto end = std::chrono::steady_clock::now() + 20s;
  const std::string said = "mqtt: another client with this id took over the session";
  while ((one.count(said) == 0 || two.count(said) == 0) && std::chrono::steady_clock::now() < end) {
    one.check();
    two.check();
    std::this_thread::sleep_for(20ms);
  }
  CHECK(one.t->stats().takeovers >= 2);
  CHECK(two.t->stats().takeovers >= 2);
  REQUIRE(one.count(said) >= 1);
  CHECK(two.count(said) >= 1);
  const auto line = *std::find_if(one.lines.begin(), one.lines.end(),
                                  [&](const std::string& l) { return l.find(said) == 0; });
  CHECK_THAT(line, Catch::Contains("'unit-S1'") &&
                       Catch::Contains("127.0.0.1:" + std::to_string(b.port())));
  // Nothing else went wrong: no refusals, no authentication or TLS failures.
  CHECK(one.t->stats().auth_failures == 0);
  CHECK(one.count("authentication failed") == 0);
}

TEST_CASE("a broker restart is no takeover: counted as none and never logged as one") {
  Broker b;
  REQUIRE_BROKER(b);
  Watched w(config_for(b, "unit-S1"));
  REQUIRE(w.t->wait_connected(3s));
  b.stop();
  for (int i = 0; i < 75; ++i) {  // 1.5 s down
    w.check();
    std::this_thread::sleep_for(20ms);
  }
  REQUIRE(b.start());
  const auto end = std::chrono::steady_clock::now() + 10s;
  while (w.t->stats().connects < 2 && std::chrono::steady_clock::now() < end) {
    w.check();
    std::this_thread::sleep_for(20ms);
  }
  w.check();
  REQUIRE(w.t->stats().connects == 2);
  CHECK(w.t->stats().takeovers == 0);
  CHECK(w.count("took over") == 0);
  for (const auto& l : w.lines) UNSCOPED_INFO(l);
  CHECK(w.count("authentication failed") == 0);
  CHECK(w.count("connected to broker") == 1);
}
