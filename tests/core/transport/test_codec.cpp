#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>

#include "swarmloc/transport/codec.hpp"

using namespace swarmloc::transport;
using nlohmann::json;

namespace {

Measurement sample_measurement() {
  Measurement m;
  m.header = {"S1", 7, 42, 12.5};
  m.target = "S2";
  m.rho = 2558.4;
  m.theta = -2.3623;
  m.sigma_rho = 10.0;
  m.sigma_theta = 0.002;
  return m;
}

std::string sample_json() {
  return *encode(sample_measurement());
}

std::string with(const std::string& field, const json& value) {
  json j = json::parse(sample_json());
  j[field] = value;
  return j.dump();
}

std::string without(const std::string& field) {
  json j = json::parse(sample_json());
  j.erase(field);
  return j.dump();
}

}  // namespace

TEST_CASE("measurement survives encode and decode unchanged") {
  auto decoded = decode(sample_json());
  REQUIRE(decoded.ok());
  REQUIRE(kind_of(*decoded) == MessageKind::measurement);
  const auto& m = std::get<Measurement>(*decoded);
  CHECK(m.header.unit == "S1");
  CHECK(m.header.epoch == 7);
  CHECK(m.header.seq == 42);
  CHECK(m.header.t == 12.5);
  CHECK(m.target == "S2");
  CHECK(m.rho == 2558.4);
  CHECK(m.theta == -2.3623);
  CHECK(m.sigma_rho == 10.0);
  CHECK(m.sigma_theta == 0.002);
}

TEST_CASE("pose with orientation carries a 3x3 covariance, without one a 2x2") {
  PoseEstimate p;
  p.header = {"S3", 1, 3, 4.0};
  p.x = 100;
  p.y = -200;
  p.phi = 0.5;
  p.cov = {4, 1, 0, 1, 9, 0, 0, 0, 1e-4};
  auto text = encode(p);
  REQUIRE(text.ok());
  CHECK(json::parse(*text)["cov"].size() == 9);
  auto back = decode(*text);
  REQUIRE(back.ok());
  const auto& q = std::get<PoseEstimate>(*back);
  CHECK(q.has_orientation);
  CHECK(q.cov[1] == 1);
  CHECK(q.cov[8] == 1e-4);

  p.has_orientation = false;
  text = encode(p);
  REQUIRE(text.ok());
  const json j = json::parse(*text);
  CHECK_FALSE(j.contains("phi"));
  CHECK(j["cov"].size() == 4);
  back = decode(*text);
  REQUIRE(back.ok());
  const auto& r = std::get<PoseEstimate>(*back);
  CHECK_FALSE(r.has_orientation);
  CHECK(r.cov[0] == 4);
  CHECK(r.cov[4] == 9);
  CHECK(r.cov[1] == 1);
}

TEST_CASE("schedule slots round-trip, an empty target means any target") {
  Schedule s;
  s.header = {"S2", 0, 5, 10.0};
  s.slots = {{"S1", 10.0, 10.5}, {"", 11.0, 12.0}};
  auto back = decode(*encode(s));
  REQUIRE(back.ok());
  const auto& r = std::get<Schedule>(*back);
  REQUIRE(r.slots.size() == 2);
  CHECK(r.slots[0].target == "S1");
  CHECK(r.slots[1].target.empty());
  CHECK(r.slots[1].end == 12.0);
}

TEST_CASE("a schedule slot's pointing hint round-trips, and a slot without one stays without") {
  Schedule s;
  s.header = {"S2", 0, 5, 10.0};
  s.slots = {
      {"S1", 10.0, 10.5, PointingHint{-1.5707963, 0.05}}, {"L1", 10.0, 10.5}, {"", 11.0, 12.0}};
  const auto text = encode(s);
  REQUIRE(text.ok());
  const json j = json::parse(*text);
  CHECK(j["slots"][0]["hint"]["bearing"] == Approx(-1.5707963));
  CHECK(j["slots"][0]["hint"]["sigma"] == Approx(0.05));
  CHECK_FALSE(
      j["slots"][1].contains("hint"));  // absent, not null: old receivers see what they always saw
  auto back = decode(*text);
  REQUIRE(back.ok());
  const auto& r = std::get<Schedule>(*back);
  REQUIRE(r.slots.size() == 3);
  REQUIRE(r.slots[0].hint.has_value());
  CHECK(r.slots[0].hint->bearing == -1.5707963);
  CHECK(r.slots[0].hint->sigma == 0.05);
  CHECK_FALSE(r.slots[1].hint.has_value());
  CHECK_FALSE(r.slots[2].hint.has_value());
  // A v1 payload written before hints existed decodes as it always did.
  auto old = decode(
      R"({"v":1,"kind":"schedule","unit":"S2","epoch":3,"seq":1,"t":2.0,"slots":[{"target":"S1","start":3.0,"end":3.5}]})");
  REQUIRE(old.ok());
  CHECK_FALSE(std::get<Schedule>(*old).slots[0].hint.has_value());
}

TEST_CASE(
    "a pointing hint that is not finite, out of range, has sigma <= 0 or no target is rejected, "
    "naming it") {
  auto encoded = [](PointingHint h, std::string target = "S1") {
    Schedule s;
    s.header = {"S2", 0, 0, 1.0};
    s.slots = {{"S1", 1.0, 2.0}, {std::move(target), 1.0, 2.0, h}};
    return encode(s);
  };
  CHECK(encoded({std::numbers::pi, 0.1}).ok());
  CHECK(encoded({-std::numbers::pi, std::numbers::pi}).ok());  // sigma up to pi
  CHECK_THAT(encoded({std::nan(""), 0.1}).error().message,
             Catch::Contains("schedule.slots[1].hint.bearing: must be a finite number"));
  CHECK_THAT(encoded({4.0, 0.1}).error().message,
             Catch::Contains("schedule.slots[1].hint.bearing"));
  CHECK_THAT(encoded({0.5, 0.0}).error().message, Catch::Contains("schedule.slots[1].hint.sigma"));
  CHECK_THAT(encoded({0.5, -0.2}).error().message, Catch::Contains("schedule.slots[1].hint.sigma"));
  CHECK_THAT(encoded({0.5, std::numeric_limits<double>::infinity()}).error().message,
             Catch::Contains("schedule.slots[1].hint.sigma: must be a finite number"));
  CHECK_THAT(encoded({0.5, 4.0}).error().message, Catch::Contains("schedule.slots[1].hint.sigma"));
  CHECK_THAT(encoded({0.5, 0.1}, "").error().message,
             Catch::Contains("schedule.slots[1].hint: a pointing hint needs a named target"));
  // The same on the receiving side, as protocol errors.
  auto payload = [](const json& hint) {
    json j = json::parse(
        R"({"v":1,"kind":"schedule","unit":"S2","seq":1,"t":2.0,"slots":[{"target":"S1","start":3.0,"end":3.5}]})");
    j["slots"][0]["hint"] = hint;
    return decode(j.dump());
  };
  CHECK(payload({{"bearing", 0.2}, {"sigma", 0.1}}).ok());
  auto r = payload({{"bearing", 0.2}, {"sigma", 0}});
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == swarmloc::hal::ErrorKind::protocol);
  CHECK_THAT(r.error().message, Catch::Contains("schedule.slots[0].hint.sigma"));
  CHECK_THAT(payload({{"bearing", 0.2}}).error().message,
             Catch::Contains("schedule.slots[0].hint.sigma: missing"));
  CHECK_THAT(payload({{"bearing", "left"}, {"sigma", 0.1}}).error().message,
             Catch::Contains("schedule.slots[0].hint.bearing: must be a number"));
  CHECK_THAT(payload(json::array({0.2, 0.1})).error().message,
             Catch::Contains("schedule.slots[0].hint: must be an object"));
  CHECK_THAT(payload({{"bearing", -7.0}, {"sigma", 0.1}}).error().message,
             Catch::Contains("schedule.slots[0].hint.bearing"));
}

TEST_CASE("decode rejects other schema versions with the version in the reason") {
  auto r = decode(with("v", 2));
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == swarmloc::hal::ErrorKind::protocol);
  CHECK_THAT(r.error().message, Catch::Contains("unsupported schema version 2"));
  CHECK_THAT(decode(without("v")).error().message, Catch::Contains("v: schema version missing"));
}

TEST_CASE("decode names the missing or mistyped field") {
  CHECK_THAT(decode(without("rho")).error().message, Catch::Contains("measurement.rho: missing"));
  CHECK_THAT(decode(with("rho", "far")).error().message,
             Catch::Contains("measurement.rho: must be a number"));
  CHECK_THAT(decode(with("seq", -1)).error().message,
             Catch::Contains("measurement.seq: must be a non-negative integer"));
  CHECK_THAT(decode(with("seq", 1.5)).error().message, Catch::Contains("measurement.seq"));
  CHECK_THAT(decode(with("kind", "telemetry")).error().message,
             Catch::Contains("unknown message kind"));
}

TEST_CASE("decode rejects bad ids, impossible numbers and oversize payloads") {
  CHECK_THAT(decode(with("unit", "S1/../x")).error().message, Catch::Contains("measurement.unit"));
  CHECK_THAT(decode(with("unit", "")).error().message, Catch::Contains("measurement.unit"));
  CHECK_THAT(decode(with("target", "#")).error().message, Catch::Contains("measurement.target"));
  CHECK_THAT(decode(with("target", "S1")).error().message,
             Catch::Contains("cannot measure itself"));
  CHECK_THAT(decode(with("sigma_rho", 0.0)).error().message,
             Catch::Contains("measurement.sigma_rho"));
  CHECK_THAT(decode(with("sigma_theta", -0.1)).error().message,
             Catch::Contains("measurement.sigma_theta"));
  CHECK_THAT(decode(with("theta", 7.0)).error().message, Catch::Contains("measurement.theta"));
  CHECK_THAT(decode(with("rho", 1e300)).error().message, Catch::Contains("measurement.rho"));
  CHECK_THAT(decode("{\"v\":1,").error().message, Catch::Contains("not valid JSON"));
  CHECK_THAT(decode("[1,2]").error().message, Catch::Contains("not a JSON object"));
  const std::string huge(kMaxPayloadBytes + 1, ' ');
  CHECK_THAT(decode(huge).error().message, Catch::Contains("exceeds"));
}

TEST_CASE("decode bounds sigma to physically meaningful values (1e-300 poisoned the estimate)") {
  CHECK_THAT(decode(with("sigma_rho", 1e-300)).error().message,
             Catch::Contains("measurement.sigma_rho: 1e-300 is outside [0.1, 10000]"));
  CHECK_THAT(decode(with("sigma_theta", 1e-300)).error().message,
             Catch::Contains("measurement.sigma_theta"));
  CHECK_THAT(decode(with("sigma_rho", 2e4)).error().message,
             Catch::Contains("measurement.sigma_rho"));
  CHECK_THAT(decode(with("sigma_theta", 4.0)).error().message,
             Catch::Contains("measurement.sigma_theta"));
  CHECK(decode(with("sigma_rho", kMinSigmaRhoMm)).ok());
  CHECK(decode(with("sigma_theta", kMinSigmaThetaRad)).ok());
  CHECK(decode(with("sigma_rho", kMaxSigmaRhoMm)).ok());
}

TEST_CASE("encode refuses a non-finite number and names it") {
  auto m = sample_measurement();
  m.rho = std::numeric_limits<double>::quiet_NaN();
  auto r = encode(m);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == swarmloc::hal::ErrorKind::invalid_argument);
  CHECK_THAT(r.error().message, Catch::Contains("measurement.rho: must be a finite number"));
  m = sample_measurement();
  m.header.t = std::numeric_limits<double>::infinity();
  CHECK_THAT(encode(m).error().message, Catch::Contains("measurement.t"));
}

TEST_CASE("pose covariance must be symmetric with non-negative variances and the right size") {
  PoseEstimate p;
  p.header = {"S3", 0, 0, 1.0};
  p.cov = {1, 2, 0, 0, 1, 0, 0, 0, 1};
  CHECK_THAT(encode(p).error().message, Catch::Contains("not symmetric"));
  p.cov = {-1, 0, 0, 0, 1, 0, 0, 0, 1};
  CHECK_THAT(encode(p).error().message, Catch::Contains("pose.cov[0][0]: variance -1 is negative"));
  p.cov = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  json j = json::parse(*encode(p));
  j["cov"] = json::array({1, 0, 0, 1});  // 2x2 but phi present
  CHECK_THAT(decode(j.dump()).error().message,
             Catch::Contains("pose.cov: must be an array of 9 numbers"));
}

TEST_CASE("schedule with too many slots or an inverted slot is rejected") {
  Schedule s;
  s.header = {"S2", 0, 0, 1.0};
  s.slots.assign(kMaxScheduleSlots + 1, ScheduleSlot{"", 1.0, 2.0});
  CHECK_THAT(encode(s).error().message, Catch::Contains("at most 64"));
  s.slots = {{"S1", 3.0, 2.0}};
  CHECK_THAT(encode(s).error().message, Catch::Contains("schedule.slots[0].end"));
}

TEST_CASE("topics follow swarmloc/<swarm>/<unit>/<kind>") {
  CHECK(topic_for("lab", "S1", MessageKind::measurement) == "swarmloc/lab/S1/measurement");
  CHECK(topic_for("lab", "S2", MessageKind::schedule) == "swarmloc/lab/S2/schedule");
  CHECK(is_valid_id("unit_07-b"));
  CHECK_FALSE(is_valid_id("a+b"));
  CHECK_FALSE(is_valid_id(std::string(33, 'a')));
}

TEST_CASE(
    "time request and reply survive encode and decode, the receive stamp never crosses the wire") {
  TimeRequest q;
  q.header = {"S2", 7, 3, 0.0};
  q.header.received = swarmloc::hal::TimePoint{std::chrono::seconds{99}};
  q.sync = {true, 3600.25, 0.0002, 0.018, -42.5, 1.5, 12};
  auto text = encode(q);
  REQUIRE(text.ok());
  CHECK(text->find("received") == std::string::npos);
  auto d = decode(*text);
  REQUIRE(d.ok());
  REQUIRE(kind_of(*d) == MessageKind::time_request);
  const auto& rq = std::get<TimeRequest>(*d);
  CHECK(rq.header.received == swarmloc::hal::TimePoint{});
  CHECK(rq.sync.synced);
  CHECK(rq.sync.offset_s == 3600.25);
  CHECK(rq.sync.drift_ppm == -42.5);
  CHECK(rq.sync.samples == 12);

  TimeReply r;
  r.header = {"S2", 99, 12, 5021.250731};
  r.request_epoch = 7;
  r.request_seq = 3;
  r.t2 = 5021.250702;
  auto rd = decode(*encode(r));
  REQUIRE(rd.ok());
  const auto& rr = std::get<TimeReply>(*rd);
  CHECK(rr.request_epoch == 7);
  CHECK(rr.request_seq == 3);
  CHECK(rr.t2 == 5021.250702);
  CHECK(rr.header.t == 5021.250731);
}

TEST_CASE(
    "a time reply sent before its request arrived, or a sync report with a negative sigma, is "
    "refused") {
  TimeReply r;
  r.header = {"S2", 99, 12, 10.0};
  r.t2 = 10.5;  // t2 > t3
  auto e = encode(r);
  REQUIRE_FALSE(e.ok());
  CHECK_THAT(e.error().message, Catch::Contains("time_reply.t2"));
  json j = json::parse(*encode(TimeReply{{"S2", 99, 12, 10.0}, 1, 1, 9.0}));
  j["t2"] = 11.0;
  auto d = decode(j.dump());
  REQUIRE_FALSE(d.ok());
  CHECK(d.error().kind == swarmloc::hal::ErrorKind::protocol);
  TimeRequest q;
  q.header = {"S2", 7, 3, 0.0};
  q.sync.sigma_s = -1;
  auto qe = encode(q);
  REQUIRE_FALSE(qe.ok());
  CHECK_THAT(qe.error().message, Catch::Contains("sync.sigma_s"));
  json jq = json::parse(*encode(TimeRequest{{"S2", 7, 3, 0.0}, {}}));
  jq["sync"].erase("synced");
  auto dq = decode(jq.dump());
  REQUIRE_FALSE(dq.ok());
  CHECK_THAT(dq.error().message, Catch::Contains("synced: missing"));
}
