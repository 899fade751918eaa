// base.yaml (core/base config.hpp) and the transport section it shares with unit.yaml.
#include <catch2/catch.hpp>

#include "swarmloc/base/config.hpp"
#include "swarmloc/runtime/config.hpp"

using namespace swarmloc;

namespace {

std::string error_of(const std::string& yaml) {
  auto r = base::parse_base_config(yaml, "base.yaml");
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == hal::ErrorKind::invalid_argument);
  return r.error().message;
}

// "x.yaml:12: transport.port: why" -> "transport.port: why" (the line differs between the files).
std::string without_place(const std::string& message) {
  const auto colon = message.find(": ");
  return colon == std::string::npos ? message : message.substr(colon + 2);
}

}  // namespace

TEST_CASE("base.yaml: an unknown key and a bad value name the file, the line and the key") {
  const std::string head = "swarm: lab\nrate_hz: 1\nschedule:\n  slot_s: 0.5\n";
  CHECK(error_of(head + "  slots: 3\nunits: [{id: S1}]\n") ==
        "base.yaml:5: schedule.slots: unknown key (known: slot_s, horizon_slots, enabled)");
  CHECK(error_of(head + "units:\n  - {id: S1}\n  - {id: S1}\n") ==
        "base.yaml:7: units[1].id: duplicate 'S1'");
  CHECK(error_of("schedule:\n  slot_s: 0.01\nunits: [{id: S1}]\n") ==
        "base.yaml:2: schedule.slot_s: must be > 0.02 (a LiDAR reading takes up to 20 ms)");
  CHECK(error_of(head + "units:\n  - {id: S1, known: yes, pose: [0, 0]}\n") ==
        "base.yaml:6: units[0].pose: expected [x_mm, y_mm, phi_rad]");
  CHECK(error_of(head + "units:\n  - {id: S1}\nlandmarks: [L1, S1]\n") ==
        "base.yaml:7: landmarks[1]: 'S1' is already a unit or landmark");
  CHECK(error_of("units: [{id: S1}]\ntime: {source: gps}\n") ==
        "base.yaml:2: time.source: 'gps' unknown (in_band, system)");
  CHECK_THAT(error_of("max_measurements: -3\nunits: [{id: S1}]\n"),
             Catch::StartsWith("base.yaml:1: max_measurements: expected an integer >= 0"));
  CHECK(error_of("max_future_s: 0\nunits: [{id: S1}]\n") ==
        "base.yaml:1: max_future_s: must be in (0, 3600]");
  CHECK(error_of("max_new_landmarks: 5000\nunits: [{id: S1}]\n") ==
        "base.yaml:1: max_new_landmarks: must be in 0..1000");
}

TEST_CASE("base.yaml: every default is the struct's, units and landmarks are read in order") {
  auto c = base::parse_base_config(
      "units:\n  - {id: S1, pose: [1, 2, 0.5], cov: [1, 4, 0.01], targets: [S2]}\n"
      "  - {id: S2, known: false, pose: [9, 9, 9]}\nlandmarks: [L1]\n",
      "base.yaml");
  REQUIRE(c.ok());
  const base::BaseConfig d;
  CHECK(c->rate_hz == d.rate_hz);
  CHECK(c->window_s == d.window_s);
  CHECK(c->max_future_s == 1.0);
  CHECK(c->max_new_landmarks == 16);
  CHECK(c->transport.kind == transport::TransportKind::in_process);
  CHECK_FALSE(c->assignment.enabled);
  REQUIRE(c->units.size() == 2);
  REQUIRE(c->units[0].pose.has_value());
  CHECK(c->units[0].pose->mean.y_mm == 2.0);
  CHECK(c->units[0].pose->cov(1, 1) == 4.0);
  CHECK(c->units[0].targets == std::vector<std::string>{"S2"});
  CHECK_FALSE(c->units[1].pose.has_value());  // known: false wins over a pose
  CHECK(c->landmarks == std::vector<std::string>{"L1"});
}

TEST_CASE("the transport section is read and checked identically in unit.yaml and base.yaml") {
  auto unit = [](const std::string& t) {
    return runtime::parse_unit_config("unit: S1\ntransport: " + t + "\ntargets: [{id: S2}]\n",
                                      "x.yaml");
  };
  auto base = [](const std::string& t) {
    return base::parse_base_config("transport: " + t + "\nunits: [{id: S1}]\n", "x.yaml");
  };
  const std::string good =
      "{kind: mqtt, host: broker.lab, port: 8883, connect_timeout_s: 5, username: S1, "
      "password_file: secrets/S1, "
      "ca_file: ca.crt, cert_file: S1.crt, key_file: S1.key, tls_version: tlsv1.3, "
      "verify_hostname: false}";
  auto u = unit(good);
  auto b = base(good);
  REQUIRE(u.ok());
  REQUIRE(b.ok());
  const auto& ut = u->transport;
  const auto& bt = b->transport;
  CHECK(ut.kind == transport::TransportKind::mqtt);
  CHECK(bt.kind == ut.kind);
  CHECK(bt.host == "broker.lab");
  CHECK(bt.host == ut.host);
  CHECK(bt.port == 8883);
  CHECK(bt.port == ut.port);
  CHECK(bt.connect_timeout_s == ut.connect_timeout_s);
  CHECK(bt.credentials.username == ut.credentials.username);
  CHECK(bt.credentials.password_file == ut.credentials.password_file);
  CHECK(bt.credentials.tls.ca_file == ut.credentials.tls.ca_file);
  CHECK(bt.credentials.tls.cert_file == ut.credentials.tls.cert_file);
  CHECK(bt.credentials.tls.key_file == ut.credentials.tls.key_file);
  CHECK(bt.credentials.tls.version == "tlsv1.3");
  CHECK(bt.credentials.tls.version == ut.credentials.tls.version);
  CHECK_FALSE(bt.credentials.tls.verify_hostname);
  CHECK_FALSE(ut.credentials.tls.verify_hostname);
  for (const std::string bad :
       {"{kind: pigeon}", "{port: 0}", "{port: http}", "{connect_timeout_s: -1}", "{hots: x}",
        "{password: p}", "{cert_file: c.crt, ca_file: ca.crt}", "{tls_version: sslv3, ca_file: c}",
        "{verify_hostname: maybe}", "[mqtt]"}) {
    INFO(bad);
    auto ue = unit(bad);
    auto be = base(bad);
    REQUIRE_FALSE(ue.ok());
    REQUIRE_FALSE(be.ok());
    CHECK_THAT(ue.error().message, Catch::StartsWith("x.yaml:2: transport"));
    CHECK_THAT(be.error().message, Catch::StartsWith("x.yaml:1: transport"));
    CHECK(without_place(ue.error().message) == without_place(be.error().message));
  }
}

TEST_CASE("the shipped configs/ files are accepted by the reader") {
  const std::filesystem::path dir = std::filesystem::path(SWARMLOC_SOURCE_DIR) / "configs";
  auto b = base::load_base_config(dir / "base.yaml");
  INFO((b ? std::string() : b.error().message));
  CHECK(b.ok());
  for (const char* name : {"unit-S1.yaml", "unit-S2.yaml", "unit-jetson.yaml"}) {
    auto u = runtime::load_unit_config(dir / name);
    INFO(name << ": " << (u ? std::string() : u.error().message));
    CHECK(u.ok());
  }
}
