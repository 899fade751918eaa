// A unit process killed and restarted, over MQTT: a private Mosquitto broker on
// loopback, `swarmloc base` and two `swarmloc unit` processes (simulated devices in the fig-3.1
// world, paced to the monotonic clock). S2 is SIGKILLed mid-run (no handler, nothing flushed)
// and started again, as a watchdog would. The restarted process publishes under a new epoch
// from seq 0; the base must count the restart, take every measurement of the new run exactly
// once and keep what the old run delivered before it died.
//
// What the kill may destroy: measurements the old process had taken but not yet handed to the
// broker (its outbox and the QoS 1 messages in flight) — and nothing of the new run, nor of the
// other unit.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "broker.hpp"
#include "process.hpp"
#include "support/refusing_broker.hpp"

namespace fs = std::filesystem;
using namespace swarmloc::test;

TEST_CASE(
    "broker + base + 2 units: a unit SIGKILLed and restarted resumes under a new epoch, the base "
    "loses nothing of the new run") {
  Broker broker;
  if (Broker::binary().empty()) {
    WARN("SKIPPED: mosquitto binary not installed (scripts/install-deps installs it)");
    return;
  }
  REQUIRE(broker.start());
  const fs::path dir =
      fs::temp_directory_path() / ("swarmloc-faults-mqtt-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string transport =
      "transport: {kind: mqtt, host: 127.0.0.1, port: " + std::to_string(broker.port()) + "}\n";
  {
    std::ofstream b(dir / "base.yaml");
    b << "swarm: ftest\n"
      << transport
      << "rate_hz: 1\nschedule: {slot_s: 0.5}\n"
         "units:\n"
         "  - {id: S1, known: true, pose: [0, 0, 0.6], targets: [S2]}\n"
         "  - {id: S2, targets: [S1]}\n";
  }
  for (const auto& [id, target] :
       std::vector<std::pair<std::string, std::string>>{{"S1", "S2"}, {"S2", "S1"}}) {
    std::ofstream u(dir / ("unit-" + id + ".yaml"));
    u << "unit: " << id << "\nswarm: ftest\n"
      << transport
      << "sim: {scenario: fig-3.1, seed: 3}\nmeasure: {readings_per_target: 5, target_timeout_s: "
         "10}\n"
      << "detector: {particles: 2000}\ntargets: [{id: " << target << "}]\n";
  }
  const std::string bin = swarmloc_binary();
  auto unit = [&](const std::string& id, int duration_s, const std::string& tag) {
    return spawn({bin, "unit", "--config", (dir / ("unit-" + id + ".yaml")).string(), "--duration",
                  std::to_string(duration_s), "--json", "-q"},
                 dir / ("unit-" + id + tag + ".json"));
  };
  auto base = spawn(
      {bin, "base", "--config", (dir / "base.yaml").string(), "--duration", "15", "--json", "-q"},
      dir / "base.json");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  auto s1 = unit("S1", 12, "");
  auto s2_first = unit("S2", 12, "-first");
  std::this_thread::sleep_for(std::chrono::seconds(5));
  kill_hard(s2_first);  // mid-run: whatever it had not sent yet dies with it
  auto s2_second = unit("S2", 7, "-second");
  const auto u1 = finish(s1);
  const auto u2 = finish(s2_second);
  const auto b = finish(base);
  INFO(b.dump() << "\n" << u1.dump() << "\n" << u2.dump());

  // The untouched unit: exactly once, nothing missing.
  CHECK(b["units"]["S1"]["accepted"] == u1["measurements"]);
  CHECK(b["units"]["S1"]["missing"] == 0);
  CHECK(b["units"]["S1"]["duplicates"] == 0);
  CHECK(b["units"]["S1"]["restarts"] == 0);

  // The restarted one: a newer epoch, seen as one restart; the new run recovered by itself
  // (it measured again) and every one of its measurements arrived once.
  const auto& s2 = b["units"]["S2"];
  CHECK(s2["restarts"] == 1);
  CHECK(s2["epoch"] == u2["epoch"]);
  CHECK(u2["flushed"] == true);
  CHECK(u2["measurements"].get<std::uint64_t>() >= 3);
  CHECK(s2["missing"] == 0);  // of the current (new) epoch
  CHECK(s2["duplicates"] == 0);
  // accepted counts both runs: the new run's all, plus what the killed run delivered.
  const auto first_run_delivered =
      s2["accepted"].get<std::uint64_t>() - u2["measurements"].get<std::uint64_t>();
  CHECK(s2["accepted"].get<std::uint64_t>() >= u2["measurements"].get<std::uint64_t>());
  CHECK(first_run_delivered >= 1);  // it had been measuring for 5 s before the kill
  CHECK(b["accepted"] ==
        b["units"]["S1"]["accepted"].get<std::uint64_t>() + s2["accepted"].get<std::uint64_t>());
  fs::remove_all(dir);
}

TEST_CASE(
    "swarmloc unit whose schedule subscription the broker refuses stops, naming the topic and the "
    "user") {
  RefusingBroker broker;
  const fs::path dir =
      fs::temp_directory_path() / ("swarmloc-refused-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    std::ofstream u(dir / "unit.yaml");
    u << "unit: S1\nswarm: ftest\ntransport: {kind: mqtt, host: 127.0.0.1, port: " << broker.port()
      << "}\n"
      << "sim: {scenario: fig-3.1, seed: 3}\ndetector: {particles: 500}\ntargets: [{id: S2}]\n";
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto u = spawn({swarmloc_binary(), "unit", "--config", (dir / "unit.yaml").string(), "--duration",
                  "20", "-q"},
                 dir / "unit.out");
  int st = 0;
  while (::waitpid(u.pid, &st, WNOHANG) != u.pid) {
    if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(15)) {
      kill_hard(u);
      FAIL("swarmloc unit still running 15 s after the broker refused its subscription");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const std::string err = slurp(dir / "unit.out.err");
  INFO(err);
  REQUIRE(WIFEXITED(st));
  CHECK(WEXITSTATUS(st) == 1);
  CHECK_THAT(err, Catch::Contains("refused the subscription to 'swarmloc/ftest/S1/") &&
                      Catch::Contains("this client"));
  CHECK(broker.subscribes() >= 1);
  fs::remove_all(dir);
}
