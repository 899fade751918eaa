#include <catch2/catch.hpp>

#include <vector>

#include "swarmloc/transport/in_process.hpp"

using namespace swarmloc::transport;

namespace {
Measurement meas(const char* unit, std::uint64_t seq) {
  Measurement m;
  m.header = {unit, 1, seq, 1.0 + static_cast<double>(seq)};
  m.target = "L1";
  m.rho = 1000.0;
  m.theta = 0.1;
  m.sigma_rho = 10.0;
  m.sigma_theta = 0.002;
  return m;
}
}  // namespace

TEST_CASE("in-process: the base receives every unit's measurements, only inside poll") {
  auto bus = InProcessBus::create();
  auto base = bus->connect("base");
  auto s1 = bus->connect("S1");
  auto s2 = bus->connect("S2");
  std::vector<std::string> got;
  REQUIRE(base->subscribe(MessageKind::measurement, "",
                          [&](const Message& m) {
                            got.push_back(header_of(m).unit + ":" +
                                          std::to_string(header_of(m).seq));
                          })
              .ok());
  REQUIRE(s1->publish(meas("S1", 0)).ok());
  REQUIRE(s2->publish(meas("S2", 0)).ok());
  REQUIRE(s1->publish(meas("S1", 1)).ok());
  CHECK(got.empty());
  CHECK(base->poll(std::chrono::milliseconds{0}) == 3);
  CHECK(got == std::vector<std::string>{"S1:0", "S2:0", "S1:1"});
  CHECK(s1->stats().published == 2);
  CHECK(base->stats().delivered == 3);
}

TEST_CASE("in-process: a unit subscription only sees its own unit's stream") {
  auto bus = InProcessBus::create();
  auto base = bus->connect("base");
  auto s2 = bus->connect("S2");
  int poses = 0;
  REQUIRE(s2->subscribe(MessageKind::pose, "S2", [&](const Message& m) {
              CHECK(header_of(m).unit == "S2");
              ++poses;
            }).ok());
  PoseEstimate p;
  p.cov = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  p.header = {"S1", 0, 0, 1.0};
  REQUIRE(base->publish(p).ok());
  p.header = {"S2", 0, 0, 1.0};
  REQUIRE(base->publish(p).ok());
  s2->poll(std::chrono::milliseconds{0});
  CHECK(poses == 1);
}

TEST_CASE("in-process: an invalid message is refused at publish, naming the field") {
  auto bus = InProcessBus::create();
  auto s1 = bus->connect("S1");
  auto m = meas("S1", 0);
  m.sigma_rho = -1;
  auto st = s1->publish(m);
  REQUIRE_FALSE(st.ok());
  CHECK_THAT(st.error().message, Catch::Contains("sigma_rho"));
  CHECK(bus->published() == 0);
}

TEST_CASE("in-process: a full inbox drops the oldest and counts it") {
  auto bus = InProcessBus::create();
  auto base = bus->connect("base", 2);
  std::vector<std::uint64_t> seqs;
  REQUIRE(base->subscribe(MessageKind::measurement, "",
                          [&](const Message& m) { seqs.push_back(header_of(m).seq); })
              .ok());
  auto s1 = bus->connect("S1");
  for (std::uint64_t i = 0; i < 5; ++i) REQUIRE(s1->publish(meas("S1", i)).ok());
  base->poll(std::chrono::milliseconds{0});
  CHECK(seqs == std::vector<std::uint64_t>{3, 4});
  CHECK(base->stats().inbox_dropped == 3);
}

TEST_CASE("in-process: a handler may publish while being polled") {
  auto bus = InProcessBus::create();
  auto base = bus->connect("base");
  auto s1 = bus->connect("S1");
  int schedules = 0;
  REQUIRE(s1->subscribe(MessageKind::schedule, "S1", [&](const Message&) { ++schedules; }).ok());
  REQUIRE(base->subscribe(MessageKind::measurement, "",
                          [&](const Message& m) {
                            Schedule s;
                            s.header = {header_of(m).unit, 0, header_of(m).seq, 2.0};
                            s.slots = {{"", 2.0, 3.0}};
                            REQUIRE(base->publish(s).ok());
                          })
              .ok());
  REQUIRE(s1->publish(meas("S1", 0)).ok());
  base->poll(std::chrono::milliseconds{0});
  s1->poll(std::chrono::milliseconds{0});
  CHECK(schedules == 1);
}

TEST_CASE(
    "in-process network: deliveries are held for the latency, in order per pair, stamped on "
    "arrival") {
  using namespace std::chrono_literals;
  swarmloc::hal::ManualClock net{swarmloc::hal::TimePoint{100s}};
  swarmloc::hal::ManualClock base_clock{swarmloc::hal::TimePoint{5000s}};
  auto bus = InProcessBus::create();
  bus->set_network(net, LinkModel{0.010, 0.004, 0.0, 0.2, 7});
  auto base = bus->connect("base", 4096, &base_clock);
  auto s1 = bus->connect("S1");
  std::vector<std::uint64_t> seqs;
  std::vector<swarmloc::hal::TimePoint> stamps;
  REQUIRE(base->subscribe(MessageKind::measurement, "",
                          [&](const Message& m) {
                            seqs.push_back(header_of(m).seq);
                            stamps.push_back(header_of(m).received);
                          })
              .ok());
  for (std::uint64_t i = 0; i < 50; ++i) REQUIRE(s1->publish(meas("S1", i)).ok());
  CHECK(bus->release_due() == 0);  // nothing arrives at once
  REQUIRE(bus->next_due());
  CHECK(*bus->next_due() >= net.now() + 6ms);
  CHECK(*bus->next_due() <= net.now() + 14ms);
  CHECK(base->poll(0ms) == 0);
  while (auto due = bus->next_due()) {
    net.advance_to(*due);
    base_clock.advance_to(swarmloc::hal::TimePoint{5000s} +
                          (*due - swarmloc::hal::TimePoint{100s}));
    bus->release_due();
  }
  CHECK(base->poll(0ms) == 50);
  std::vector<std::uint64_t> want(50);
  for (std::uint64_t i = 0; i < 50; ++i) want[i] = i;
  CHECK(seqs == want);  // jitter never reorders one sender's stream
  // Stamped with the receiver's clock when the network delivered them, not when polled.
  CHECK(stamps.front() >= swarmloc::hal::TimePoint{5000s} + 6ms);
  CHECK(stamps.back() <= swarmloc::hal::TimePoint{5000s} + 14ms);
}

TEST_CASE(
    "in-process network: a lost segment arrives a retransmission later, and a closed endpoint's "
    "deliveries die") {
  using namespace std::chrono_literals;
  swarmloc::hal::ManualClock net;
  auto bus = InProcessBus::create();
  bus->set_network(net, LinkModel{0.001, 0.0, 0.5, 0.2, 1});
  auto base = bus->connect("base");
  auto s1 = bus->connect("S1");
  int got = 0;
  REQUIRE(base->subscribe(MessageKind::measurement, "", [&](const Message&) { ++got; }).ok());
  for (std::uint64_t i = 0; i < 40; ++i) REQUIRE(s1->publish(meas("S1", i)).ok());
  CHECK(bus->retransmitted() > 5);
  CHECK(bus->retransmitted() < 35);
  net.advance(50ms);
  bus->release_due();
  base->poll(0ms);
  CHECK(got < 40);  // the first retransmitted one holds back everything after it
  net.advance(1s);
  bus->release_due();
  base->poll(0ms);
  CHECK(got == 40);
  for (std::uint64_t i = 40; i < 45; ++i) REQUIRE(s1->publish(meas("S1", i)).ok());
  base.reset();
  CHECK_FALSE(bus->next_due());
}
