// Test helpers for tests that run `swarmloc` processes: spawn one with stdout/stderr to files,
// wait for it and parse its --json output, or kill it hard (a crashed or power-cut unit).
#pragma once

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

extern char** environ;

namespace swarmloc::test {

struct Process {
  pid_t pid = -1;
  std::filesystem::path out;  // stdout; stderr goes to out + ".err"
};

inline Process spawn(const std::vector<std::string>& args, const std::filesystem::path& out) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  const std::string err = out.string() + ".err";
  posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  std::vector<std::string> a = args;
  std::vector<char*> argv;
  for (auto& s : a) argv.push_back(s.data());
  argv.push_back(nullptr);
  Process p;
  p.out = out;
  REQUIRE(posix_spawn(&p.pid, argv[0], &fa, nullptr, argv.data(), environ) == 0);
  posix_spawn_file_actions_destroy(&fa);
  return p;
}

inline std::string slurp(const std::filesystem::path& f) {
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Waits for a normal exit with status 0 and parses its stdout as JSON.
inline nlohmann::json finish(const Process& p) {
  int st = 0;
  REQUIRE(::waitpid(p.pid, &st, 0) == p.pid);
  const std::string out = slurp(p.out), err = slurp(p.out.string() + ".err");
  INFO(p.out.string() << ": " << out << err.substr(0, 2000));
  REQUIRE(WIFEXITED(st));
  REQUIRE(WEXITSTATUS(st) == 0);
  return nlohmann::json::parse(out);
}

// SIGKILL: no handler runs, nothing is flushed (what a crash or a pulled plug does).
inline void kill_hard(const Process& p) {
  REQUIRE(::kill(p.pid, SIGKILL) == 0);
  int st = 0;
  REQUIRE(::waitpid(p.pid, &st, 0) == p.pid);
  REQUIRE(WIFSIGNALED(st));
  CHECK(WTERMSIG(st) == SIGKILL);
}

// base.yaml and unit-S1/S2/S3.yaml in `dir` for a three-unit swarm of the fig-3.1 world (S1 an
// anchor, every unit ranging the other two) on the broker at 127.0.0.1:`port`.
inline void write_three_unit_swarm(const std::filesystem::path& dir, const std::string& swarm,
                                   int port) {
  const std::string transport =
      "transport: {kind: mqtt, host: 127.0.0.1, port: " + std::to_string(port) + "}\n";
  {
    std::ofstream b(dir / "base.yaml");
    b << "swarm: " << swarm << "\n"
      << transport
      << "rate_hz: 1\nschedule: {slot_s: 0.5}\n"
         "units:\n"
         "  - {id: S1, known: true, pose: [0, 0, 0.6], targets: [S2, S3]}\n"
         "  - {id: S2, targets: [S1, S3]}\n"
         "  - {id: S3, targets: [S1, S2]}\n";
  }
  const std::vector<std::pair<std::string, std::string>> units{{"S1", "[{id: S2}, {id: S3}]"},
                                                               {"S2", "[{id: S1}, {id: S3}]"},
                                                               {"S3", "[{id: S1}, {id: S2}]"}};
  for (const auto& [id, targets] : units) {
    std::ofstream u(dir / ("unit-" + id + ".yaml"));
    u << "unit: " << id << "\nswarm: " << swarm << "\n"
      << transport
      << "sim: {scenario: fig-3.1, seed: 3}\nmeasure: {readings_per_target: 5, target_timeout_s: "
         "10}\n"
      << "detector: {particles: 2000}\ntargets: " << targets << "\n";
  }
}

// `swarmloc ARGS 2>&1` through the shell: its exit code and everything it printed
// (`redirect` " 2>/dev/null": stdout only).
struct Run {
  int code = -1;
  std::string out;
};
inline Run run_swarmloc(const std::string& args, const std::string& redirect = " 2>&1") {
  const std::string cmd = std::string(SWARMLOC_BINARY_DIR) + "/bin/swarmloc " + args + redirect;
  Run r;
  FILE* p = ::popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int st = ::pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

inline std::string swarmloc_binary() {
  return std::string(SWARMLOC_BINARY_DIR) + "/bin/swarmloc";
}

}  // namespace swarmloc::test
