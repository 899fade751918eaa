// Separate machines on one host: a private Mosquitto broker on loopback, `swarmloc base` and
// three `swarmloc unit` processes (simulated devices in the fig-3.1 world), each process in its
// own time namespace so that every CLOCK_MONOTONIC differs by hours from the others, both ways
// (as Jetsons booted at different times). One unit is stopped mid-run and started again in yet
// another namespace (a reboot). Every unit must sync to the base's clock and measure, the base
// must accept every measurement exactly once and publish poses, and the base's report must show
// each unit's clock offset as the namespaces set it.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "broker.hpp"
#include "process.hpp"

namespace {

namespace fs = std::filesystem;
using namespace swarmloc::test;

// unshare(1) --time needs Linux >= 5.6 and CAP_SYS_ADMIN (root, as CI runs).
bool time_namespaces_work() {
  return std::system("unshare --time --monotonic=3600 --fork true >/dev/null 2>&1") == 0;
}

// SIGTERM to the swarmloc process itself: `unshare --fork` waits for its child and does not
// pass signals on, so under it the signal goes to the child it forked.
void stop_gracefully(const Process& p, bool under_unshare) {
  pid_t target = p.pid;
  if (under_unshare) {
    std::ifstream children("/proc/" + std::to_string(p.pid) + "/task/" + std::to_string(p.pid) +
                           "/children");
    REQUIRE(children >> target);
  }
  REQUIRE(::kill(target, SIGTERM) == 0);
}

}  // namespace

TEST_CASE(
    "base and units in their own time namespaces, hours apart, one unit rebooted: all sync, "
    "measure, exactly once") {
  Broker broker;
  if (Broker::binary().empty()) {
    WARN("SKIPPED: mosquitto binary not installed (scripts/install-deps installs it)");
    return;
  }
  const bool namespaces = time_namespaces_work();
  if (!namespaces)
    WARN(
        "time namespaces unavailable here (unshare --time failed: needs Linux >= 5.6 and "
        "CAP_SYS_ADMIN): every process "
        "runs on the host's one monotonic clock, so this run does NOT test separate clocks");
  REQUIRE(broker.start());
  const fs::path dir =
      fs::temp_directory_path() / ("swarmloc-timens-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  write_three_unit_swarm(dir, "tns", broker.port());
  // Monotonic offsets (s) of each process's namespace: the base 2 h up; S1 booted 2 h after it,
  // S2 2 h before it, S3 1 h after; S2's second run another boot, 8 h up.
  const std::map<std::string, long> offset{
      {"base", 7200}, {"S1", 0}, {"S2", 14400}, {"S3", 3600}, {"S2-again", 28800}};
  const std::string bin = swarmloc_binary();
  auto in_namespace = [&](const std::string& who, std::vector<std::string> args) {
    if (!namespaces) return args;
    std::vector<std::string> wrapped{"/usr/bin/unshare", "--time",
                                     "--monotonic=" + std::to_string(offset.at(who)), "--fork"};
    wrapped.insert(wrapped.end(), args.begin(), args.end());
    return wrapped;
  };
  auto unit = [&](const std::string& id, const std::string& who, int duration_s) {
    return spawn(
        in_namespace(who, {bin, "unit", "--config", (dir / ("unit-" + id + ".yaml")).string(),
                           "--duration", std::to_string(duration_s), "--json", "-q"}),
        dir / (who + ".json"));
  };
  auto base = spawn(in_namespace("base", {bin, "base", "--config", (dir / "base.yaml").string(),
                                          "--duration", "22", "--json", "-q"}),
                    dir / "base.json");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  auto s1 = unit("S1", "S1", 15);
  auto s2 = unit("S2", "S2", 15);
  auto s3 = unit("S3", "S3", 15);
  std::this_thread::sleep_for(std::chrono::seconds(7));
  stop_gracefully(s2, namespaces);  // the robot is rebooted: its unit process stops ...
  const auto u2_first = finish(s2);
  auto s2_again = unit("S2", "S2-again", 10);  // ... and comes back on a new boot's clock
  const auto u1 = finish(s1), u3 = finish(s3), u2_second = finish(s2_again);
  const auto b = finish(base);
  INFO("base: " << b.dump() << "\nS1: " << u1.dump() << "\nS2: " << u2_first.dump()
                << "\nS2 again: " << u2_second.dump() << "\nS3: " << u3.dump());

  for (const auto* u : {&u1, &u2_first, &u2_second, &u3}) {
    CHECK((*u)["time_sync"]["state"] == "synced");
    CHECK((*u)["measurements"].get<std::uint64_t>() >= 1);
    CHECK((*u)["flushed"] == true);
    CHECK((*u)["outbox_dropped"] == 0);
  }
  // Exactly once, per unit, across S2's two runs.
  CHECK(b["units"]["S1"]["accepted"] == u1["measurements"]);
  CHECK(b["units"]["S3"]["accepted"] == u3["measurements"]);
  CHECK(b["units"]["S2"]["accepted"].get<std::uint64_t>() ==
        u2_first["measurements"].get<std::uint64_t>() +
            u2_second["measurements"].get<std::uint64_t>());
  for (const char* id : {"S1", "S2", "S3"}) {
    CHECK(b["units"][id]["missing"] == 0);
    CHECK(b["units"][id]["duplicates"] == 0);
  }
  CHECK(b["units"]["S2"]["restarts"] == 1);
  CHECK(b["units"]["S2"]["epoch"] == u2_second["epoch"]);
  CHECK(b["poses_published"].get<std::uint64_t>() > 0);
  // The offsets the units fitted are the namespaces' (base − unit), to well under a millisecond
  // of sync error plus the few ms the processes' start-up sets apart.
  if (namespaces) {
    CHECK(std::abs(u1["time_sync"]["offset_s"].get<double>() - 7200.0) < 0.5);
    CHECK(std::abs(u3["time_sync"]["offset_s"].get<double>() - 3600.0) < 0.5);
    CHECK(std::abs(u2_second["time_sync"]["offset_s"].get<double>() + 21600.0) < 0.5);
    CHECK(std::abs(b["units"]["S1"]["time_sync"]["offset_s"].get<double>() - 7200.0) < 0.5);
  }
  for (const char* id : {"S1", "S2", "S3"}) CHECK(b["units"][id]["time_sync"]["synced"] == true);
  fs::remove_all(dir);
}
