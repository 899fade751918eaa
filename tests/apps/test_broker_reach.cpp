// "The broker is really there, or we say so": `swarmloc unit` and `swarmloc base` pointed at a
// broker they cannot reach (a refused loopback port, a host name under .invalid) name host, port
// and reason at once, give up after transport.connect_timeout_s with exit 3, and a --duration
// run that delivered nothing never claims "outbox flushed" nor exits 0. No broker is started:
// these run wherever the swarmloc binary has the MQTT backend.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "process.hpp"
#include "support/unreachable_port.hpp"

namespace fs = std::filesystem;
using namespace swarmloc::test;

namespace {

struct Exit {
  int code = -1;
  double seconds = 0;
  std::string out, err;
};

// Runs to the end (killed after `limit`: a process still waiting then is the failure).
Exit run(const std::vector<std::string>& args, const fs::path& out, std::chrono::seconds limit) {
  const auto t0 = std::chrono::steady_clock::now();
  auto p = spawn(args, out);
  int st = 0;
  while (::waitpid(p.pid, &st, WNOHANG) != p.pid) {
    if (std::chrono::steady_clock::now() - t0 > limit) {
      kill_hard(p);
      FAIL("still running after " << limit.count() << " s: " << slurp(out.string() + ".err"));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  Exit e;
  e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  e.out = slurp(out);
  e.err = slurp(out.string() + ".err");
  REQUIRE(WIFEXITED(st));
  e.code = WEXITSTATUS(st);
  return e;
}

class Dir {
 public:
  explicit Dir(const std::string& tag)
      : path_(fs::temp_directory_path() /
              ("swarmloc-reach-" + tag + "-" + std::to_string(::getpid()))) {
    fs::create_directories(path_);
  }
  ~Dir() { fs::remove_all(path_); }
  [[nodiscard]] const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

fs::path write_unit(const fs::path& dir, const std::string& transport) {
  const auto f = dir / "unit.yaml";
  std::ofstream u(f);
  u << "unit: S1\nswarm: reach\ntransport: {kind: mqtt, " << transport << "}\n"
    << "sim: {scenario: fig-3.1, seed: 3}\nmeasure: {readings_per_target: 5, target_timeout_s: "
       "10}\n"
    << "detector: {particles: 500}\ntargets: [{id: S2}]\n";
  return f;
}

fs::path write_base(const fs::path& dir, const std::string& transport) {
  const auto f = dir / "base.yaml";
  std::ofstream b(f);
  b << "swarm: reach\ntransport: {kind: mqtt, " << transport << "}\n"
    << "rate_hz: 1\nunits:\n  - {id: S1, known: true, pose: [0, 0, 0], targets: [S2]}\n  - {id: "
       "S2, targets: [S1]}\n";
  return f;
}

std::string closed_port_transport(const UnreachablePort& port, int connect_timeout_s) {
  return "host: 127.0.0.1, port: " + std::to_string(port.port()) +
         ", connect_timeout_s: " + std::to_string(connect_timeout_s);
}

}  // namespace

TEST_CASE(
    "swarmloc unit against a refused port gives up after connect_timeout_s with exit 3, naming "
    "host:port and the reason") {
  Dir dir("unit-refused");
  UnreachablePort closed;
  const auto cfg = write_unit(dir.path(), closed_port_transport(closed, 2));
  const auto e = run({swarmloc_binary(), "unit", "--config", cfg.string()}, dir.path() / "unit.out",
                     std::chrono::seconds(20));
  INFO(e.err);
  CHECK(e.code == 3);
  CHECK(e.seconds < 10);
  const std::string broker = "127.0.0.1:" + std::to_string(closed.port());
  // Logged at the first attempt, not only at the end ...
  CHECK_THAT(e.err, Catch::Contains("mqtt: cannot reach broker " + broker +
                                    ": connection refused (retrying in 1 s)"));
  // ... and the reason it stops.
  CHECK_THAT(e.err, Catch::Contains("swarmloc unit: timeout: mqtt: cannot reach broker " + broker +
                                    ": connection refused; no connection "
                                    "within transport.connect_timeout_s = 2 s"));
  CHECK_THAT(e.out, !Catch::Contains("flushed"));
}

TEST_CASE(
    "swarmloc base against a refused port gives up after connect_timeout_s with exit 3, naming "
    "host:port and the reason") {
  Dir dir("base-refused");
  UnreachablePort closed;
  const auto cfg = write_base(dir.path(), closed_port_transport(closed, 2));
  const auto e = run({swarmloc_binary(), "base", "--config", cfg.string()}, dir.path() / "base.out",
                     std::chrono::seconds(20));
  INFO(e.err);
  CHECK(e.code == 3);
  CHECK(e.seconds < 10);
  const std::string broker = "127.0.0.1:" + std::to_string(closed.port());
  CHECK_THAT(e.err, Catch::Contains("mqtt: cannot reach broker " + broker +
                                    ": connection refused (retrying in 1 s)"));
  CHECK_THAT(e.err, Catch::Contains("swarmloc base: timeout: mqtt: cannot reach broker " + broker +
                                    ": connection refused; no connection "
                                    "within transport.connect_timeout_s = 2 s"));
}

TEST_CASE("swarmloc unit and base name a broker host that does not resolve as an unknown host") {
  Dir dir("unknown-host");
  const std::string transport = "host: no-such-host.invalid, port: 1883, connect_timeout_s: 1";
  const auto unit = write_unit(dir.path(), transport);
  const auto base = write_base(dir.path(), transport);
  // transport: is line 3 of the unit's file and line 2 of the base's.
  for (const auto& [cmd, cfg, line] : {std::tuple{"unit", unit, 3}, std::tuple{"base", base, 2}}) {
    const auto e = run({swarmloc_binary(), cmd, "--config", cfg.string()},
                       dir.path() / (std::string(cmd) + ".out"), std::chrono::seconds(20));
    INFO(cmd << ": " << e.err);
    CHECK(e.code == 3);
    CHECK_THAT(e.err, Catch::Contains("cannot reach broker no-such-host.invalid:1883: "));
    // NXDOMAIN from a resolver; without one (an offline machine) the lookup itself fails.
    CHECK_THAT(e.err, Catch::Contains("unknown host 'no-such-host.invalid'") ||
                          Catch::Contains("DNS lookup of 'no-such-host.invalid' failed"));
  }
}

TEST_CASE(
    "a --duration run that never reached the broker exits 3 and does not say 'outbox flushed'") {
  Dir dir("duration");
  UnreachablePort closed;
  const auto unit = write_unit(dir.path(), closed_port_transport(closed, 60));
  const auto base = write_base(dir.path(), closed_port_transport(closed, 0));
  const auto bin = swarmloc_binary();
  const auto limit = std::chrono::seconds(25);
  const auto text = run({bin, "unit", "--config", unit.string(), "--duration", "2"},
                        dir.path() / "unit.out", limit);
  {
    INFO(text.out << text.err);
    CHECK(text.code == 3);
    CHECK_THAT(text.out, !Catch::Contains("outbox flushed"));
    CHECK_THAT(text.out, Catch::Contains("never connected to the broker"));
    CHECK_THAT(text.err, Catch::Contains("swarmloc unit: disconnected: mqtt: never connected "
                                         "during this run: cannot reach broker 127.0.0.1:" +
                                         std::to_string(closed.port()) + ": connection refused"));
  }
  const auto json = run({bin, "unit", "--config", unit.string(), "--duration", "2", "--json", "-q"},
                        dir.path() / "unit.json", limit);
  {
    INFO(json.out << json.err);
    CHECK(json.code == 3);
    const auto j = nlohmann::json::parse(json.out);
    CHECK(j["error"] == "disconnected");
    CHECK(j["connected"] == false);
    CHECK(j["connects"] == 0);
    CHECK(j["flushed"] == false);
    CHECK(j["connect_failures"].get<int>() >= 1);
    CHECK_THAT(j["last_connect_error"].get<std::string>(), Catch::Contains("connection refused"));
    CHECK(j["unacknowledged"] == j["measurements"]);
  }
  // connect_timeout_s: 0 waits for ever; the end of the run still says nothing arrived.
  const auto b = run({bin, "base", "--config", base.string(), "--duration", "2", "--json", "-q"},
                     dir.path() / "base.json", limit);
  {
    INFO(b.out << b.err);
    CHECK(b.code == 3);
    const auto j = nlohmann::json::parse(b.out);
    CHECK(j["connected"] == false);
    CHECK_THAT(j["message"].get<std::string>(), Catch::Contains("never connected"));
  }
}

TEST_CASE(
    "a negative transport.connect_timeout_s stops unit and base at start, naming file and key") {
  Dir dir("bad-timeout");
  const std::string transport = "host: 127.0.0.1, port: 1883, connect_timeout_s: -5";
  const auto unit = write_unit(dir.path(), transport);
  const auto base = write_base(dir.path(), transport);
  // transport: is line 3 of the unit's file and line 2 of the base's.
  for (const auto& [cmd, cfg, line] : {std::tuple{"unit", unit, 3}, std::tuple{"base", base, 2}}) {
    const auto e = run({swarmloc_binary(), cmd, "--config", cfg.string()},
                       dir.path() / (std::string(cmd) + ".out"), std::chrono::seconds(20));
    INFO(cmd << ": " << e.err);
    CHECK(e.code == 2);
    CHECK_THAT(e.err, Catch::Contains(cfg.string() + ":" + std::to_string(line) +
                                      ": transport.connect_timeout_s: must be >= 0"));
  }
}
