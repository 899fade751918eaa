// The MQTT integration test: a private Mosquitto broker on loopback, `swarmloc base`
// and three `swarmloc unit` processes (simulated devices in the fig-3.1 world, paced to the
// monotonic clock). The broker is stopped and restarted mid-run; at the end the base must have
// accepted every measurement each unit published exactly once (by sequence number: nothing
// missing, every resent duplicate dropped).
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "broker.hpp"
#include "process.hpp"

namespace {

namespace fs = std::filesystem;
using swarmloc::test::finish;
using swarmloc::test::Process;
using swarmloc::test::spawn;

}  // namespace

TEST_CASE("broker + base + 3 units on loopback: a broker restart loses and duplicates nothing") {
  swarmloc::test::Broker broker;
  if (swarmloc::test::Broker::binary().empty()) {
    WARN("SKIPPED: mosquitto binary not installed (scripts/install-deps installs it)");
    return;
  }
  REQUIRE(broker.start());
  const fs::path dir = fs::temp_directory_path() / ("swarmloc-mqtt-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  swarmloc::test::write_three_unit_swarm(dir, "itest", broker.port());
  const std::vector<std::string> units{"S1", "S2", "S3"};
  const std::string bin = std::string(SWARMLOC_BINARY_DIR) + "/bin/swarmloc";
  auto base = spawn({bin, "base", "--config", (dir / "base.yaml").string(), "--duration", "16",
                     "--json", "-q", "--record", (dir / "base.log.jsonl").string()},
                    dir / "base.json");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  std::vector<Process> procs;
  for (const auto& id : units)
    procs.push_back(spawn({bin, "unit", "--config", (dir / ("unit-" + id + ".yaml")).string(),
                           "--duration", "11", "--json", "-q"},
                          dir / ("unit-" + id + ".json")));
  std::this_thread::sleep_for(std::chrono::seconds(5));
  broker.stop();  // mid-run: units keep measuring into their outboxes
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  REQUIRE(broker.start());  // same port, persistence kept the base's queued messages
  std::vector<nlohmann::json> unit_stats;
  for (const auto& p : procs) unit_stats.push_back(finish(p));
  const auto b = finish(base);
  INFO(b.dump());
  std::uint64_t published = 0;
  for (const auto& u : unit_stats) {
    INFO(u.dump());
    const std::string id = u["unit"];
    CHECK(u["flushed"] == true);
    CHECK(u["outbox_dropped"] == 0);
    published += u["measurements"].get<std::uint64_t>();
    // Exactly once: every seq number of the unit's epoch accepted, none missing.
    CHECK(b["units"][id]["accepted"] == u["measurements"]);
    CHECK(b["units"][id]["missing"] == 0);
    CHECK(b["units"][id]["epoch"] == u["epoch"]);
  }
  // Enough traffic that the outage mattered: 3 real-time unit processes for 11 s gave 20 on a
  // loaded 2-core CI machine, ~30 idle. Exactly-once is what the checks above prove.
  CHECK(published >= 10);
  CHECK(b["accepted"] == published);
  CHECK(b["connects"].get<int>() >= 2);  // it did reconnect after the restart

  // The base's log: every measurement it took in, replayed through its estimator and another.
  CHECK(b["record"]["failures"] == 0);
  CHECK(b["record"]["records"].get<std::uint64_t>() > published);
  for (const char* plugin : {"gaussian", "joint"}) {
    const auto r = swarmloc::test::run_swarmloc("replay --json --plugin " + std::string(plugin) +
                                                    " --log " + (dir / "base.log.jsonl").string(),
                                                " 2>/dev/null");
    INFO(r.out);
    REQUIRE(r.code == 0);
    const auto j = nlohmann::json::parse(r.out)["metrics"]["replay"];
    CHECK(j["plugin"] == plugin);
    CHECK(j["received"] == published);
    CHECK(j["accepted"] == published);
    CHECK(j["solves"].get<int>() >= 10);  // 1 Hz over the 16 s run
    CHECK(j["truncated"] == false);
  }
  fs::remove_all(dir);
}
