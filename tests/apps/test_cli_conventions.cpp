// The conventions every `swarmloc` command shares, checked on the executable: one exit-code
// table, unknown commands named with the valid ones, every positional described, the commands
// the docs and configs recommend exist, progress on stderr, output that streams.
#include <array>
#include <atomic>
#include <catch2/catch.hpp>

#include "process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;
using swarmloc::test::run_swarmloc;

fs::path temp_dir(const std::string& name) {
  auto d = fs::temp_directory_path() / ("swarmloc-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}

// A valid two-unit problem (docs/estimation.md): what `estimate` solves when nothing else fails.
constexpr const char* kProblem =
    R"({"units": [{"id": "S1", "pose": {"x": 0, "y": 0, "phi": 0}}, {"id": "S2"}],
        "landmarks": [], "measurements": [{"from": "S1", "to": "S2", "rho": 2558.4,
        "theta": -2.3623, "sigma_rho": 10.0, "sigma_theta": 0.002}]})";

// The commands named in `swarmloc ARGS --help`'s "Subcommands:" section.
std::vector<std::string> subcommands(const std::string& args) {
  const auto r = run_swarmloc(args + " --help");
  REQUIRE(r.code == 0);
  std::vector<std::string> names;
  std::istringstream in(r.out);
  bool in_section = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("Subcommands:", 0) == 0) {
      in_section = true;
      continue;
    }
    if (in_section && line.empty()) break;
    std::smatch m;
    if (in_section && std::regex_search(line, m, std::regex("^  ([a-z][a-z0-9-]*)")))
      names.push_back(m[1]);
  }
  return names;
}

// `swarmloc WORDS --help` for the docs' command lines, safe to run from several threads (no
// Catch assertion inside): its exit code and output, and the words it ran with. CLI11 checks an
// existing file before --help, so an example's unit.yaml that is not here becomes /dev/null.
struct HelpRun {
  int code = -1;
  std::string out;
  std::vector<std::string> words;
};

HelpRun help_of(std::vector<std::string> words) {
  HelpRun r;
  for (int attempt = 0; attempt < 4; ++attempt) {
    std::string args;
    for (const auto& w : words) args += (args.empty() ? "" : " ") + w;
    const std::string cmd =
        swarmloc::test::swarmloc_binary() + " " + args + " --help </dev/null 2>&1";
    r.out.clear();
    FILE* p = ::popen(cmd.c_str(), "r");
    if (!p) return r;
    std::array<char, 4096> buf{};
    while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
    const int st = ::pclose(p);
    r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    std::smatch nf;
    if (!std::regex_search(r.out, nf, std::regex("File does not exist: (\\S+)"))) break;
    for (auto& w : words)
      if (w == nf[1].str()) w = "/dev/null";
  }
  r.words = std::move(words);
  return r;
}

}  // namespace

TEST_CASE("Every command exits 2 for a missing config, an unknown plugin and a bad option") {
  const auto dir = temp_dir("exit-codes");
  write(dir / "problem.json", kProblem);
  write(dir / "image.txt", "not an image\n");
  swarmloc::test::write_three_unit_swarm(dir, "codes", 1);
  const std::string missing = (dir / "no-such.yaml").string();
  const std::string problem = (dir / "problem.json").string();
  struct Case {
    std::string args;
    int code;
  };
  const std::vector<Case> cases{
      // A config file that is not there.
      {"estimate --input " + problem + " --config " + missing, 2},
      {"base --config " + missing, 2},
      {"unit --config " + missing, 2},
      {"detect --image " + (dir / "image.txt").string() + " --config " + missing, 2},
      {"camera latency --config " + missing, 2},
      {"sim --scenario " + missing, 2},
      // An estimator plugin that does not exist.
      {"estimate --input " + problem + " --plugin no-such-plugin", 2},
      {"accuracy --network fig-3.1 --trials 1 --plugin no-such-plugin", 2},
      {"sim --scenario fig-3.1 --plugin no-such-plugin", 2},
      {"base --config " + (dir / "base.yaml").string() + " --plugin no-such-plugin", 2},
      // An input file that is not there (as for a config: what was typed is wrong).
      {"estimate --input " + (dir / "no-such.json").string(), 2},
      {"calibrate --input " + (dir / "no-such.json").string(), 2},
      {"accuracy --input " + (dir / "no-such.json").string() + " --truth " + problem, 2},
      // A file that is there but is not what it should be: the command ran and failed.
      {"detect --image " + (dir / "image.txt").string(), 1},
      // CLI11's own parse errors (104-114 before): 2.
      {"estimate --no-such-option", 2},
      {"sim --scenario fig-3.1 --seed many", 2},
      {"dxl --port sim: scan --max-id 999", 2},
      {"dxl --port sim: ping", 2},
      {"lidar --sim read --count 0", 2},
      {"lidar --sim --bus /dev/i2c-1 probe", 2},
      {"camera list --no-such-option", 2},
      {"devices --no-such-option", 2},
      {"dxl-sim --baud", 2},
      {"unit", 2},
  };
  for (const auto& c : cases) {
    const auto r = run_swarmloc(c.args);
    INFO("swarmloc " << c.args << "\n" << r.out);
    CHECK(r.code == c.code);
  }
  fs::remove_all(dir);
}

TEST_CASE("Ran and found nothing is exit 4: detect without a landmark, dxl scan without a servo") {
  const auto dir = temp_dir("not-found");
  {
    // A grey 64 x 48 binary PPM: no colour, no landmark.
    std::ofstream f(dir / "grey.ppm", std::ios::binary);
    f << "P6\n64 48\n255\n" << std::string(64 * 48 * 3, '\x80');
  }
  auto r = run_swarmloc("detect --image " + (dir / "grey.ppm").string() + " --iterations 3");
  INFO(r.out);
  CHECK(r.code == 4);
  CHECK_THAT(r.out, Catch::Contains("no landmark"));

  // A pseudo-terminal nobody answers on: the scan runs, and no servo replies.
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  REQUIRE(master >= 0);
  REQUIRE(::grantpt(master) == 0);
  REQUIRE(::unlockpt(master) == 0);
  const std::string slave = ::ptsname(master);
  r = run_swarmloc("dxl --port " + slave + " scan --max-id 2");
  INFO(r.out);
  CHECK(r.code == 4);
  CHECK_THAT(r.out, Catch::Contains("no servo answered"));
  ::close(master);
  fs::remove_all(dir);
}

TEST_CASE("An unknown or missing command is named, with the valid ones, at every level") {
  struct Case {
    std::string args, says, lists;
  };
  const std::vector<Case> cases{
      {"frobnicate", "swarmloc: unknown command 'frobnicate'", "sim"},
      {"", "swarmloc: a command is required", "dxl"},
      {"dxl --port sim: pong", "swarmloc dxl: unknown command 'pong'", "sync-write"},
      {"dxl --port sim:", "swarmloc dxl: a command is required", "scan"},
      {"lidar --sim frob", "swarmloc lidar: unknown command 'frob'", "characterize"},
      {"camera modes", "swarmloc camera: unknown command 'modes'", "formats"},
  };
  for (const auto& c : cases) {
    const auto r = run_swarmloc(c.args);
    INFO("swarmloc " << c.args << "\n" << r.out);
    CHECK(r.code == 2);
    CHECK_THAT(r.out, Catch::Contains(c.says));
    CHECK_THAT(r.out, Catch::Contains("the commands are: ") && Catch::Contains(c.lists));
  }
}

TEST_CASE("Every help ends with the exit codes and describes every positional") {
  const auto root = run_swarmloc("--help");
  REQUIRE(root.code == 0);
  CHECK_THAT(root.out, Catch::Contains("Exit codes") && Catch::Contains("4  not found"));
  std::vector<std::string> commands;
  for (const auto& c : subcommands("")) {
    commands.push_back(c);
    for (const auto& s : subcommands(c)) commands.push_back(c + " " + s);
  }
  CHECK(commands.size() > 25);
  // A positional's entry: "  NAME TYPE[ x N][ REQUIRED]  description", the description on
  // the same line or (a long name) on the next, indented.
  const std::regex entry(
      "([A-Z][A-Z.=]*(?: [A-Z][A-Z.=]*)*) (INT|UINT|FLOAT|TEXT|FILE|NAME)\\b(.*)");
  for (const auto& c : commands) {
    const auto r = run_swarmloc(c + " --help");
    INFO("swarmloc " << c << " --help\n" << r.out);
    CHECK(r.code == 0);
    CHECK_THAT(r.out, Catch::Contains("Exit codes: 0 ok, 1 failure, 2 usage/config, 3 device, "
                                      "4 found nothing"));
    std::vector<std::string> entries;
    std::istringstream in(r.out);
    bool in_section = false;
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("Positionals:", 0) == 0) {
        in_section = true;
        continue;
      }
      if (!in_section) continue;
      if (line.empty()) break;
      if (line.rfind("   ", 0) == 0 && !entries.empty())
        entries.back() += line;
      else
        entries.push_back(line.substr(2));
    }
    for (const auto& e : entries) {
      std::smatch m;
      INFO(e);
      REQUIRE(std::regex_match(e, m, entry));
      CHECK(std::regex_search(m[3].str(), std::regex("[a-z]{3,}")));  // a description
    }
  }
}

TEST_CASE("--help shows the defaults and one spelling for a duration and for fig-3.1") {
  auto r = run_swarmloc("detect --help");
  CHECK_THAT(r.out, Catch::Contains("--iterations INT:INT in [1 - 10000]=30") ||
                        Catch::Contains("--iterations INT [30]"));
  CHECK_THAT(r.out, Catch::Matches("[\\s\\S]*--hue-tolerance[^\\n]*12[\\s\\S]*"));
  r = run_swarmloc("lidar read --help");
  CHECK_THAT(r.out, Catch::Matches("[\\s\\S]*--count[^\\n]*10[\\s\\S]*"));
  r = run_swarmloc("dxl-sim --help");
  CHECK_THAT(r.out, Catch::Contains("--duration ") && !Catch::Contains("--duration-s"));
  r = run_swarmloc("accuracy --help");
  CHECK_THAT(r.out, Catch::Contains("fig-3.1") && !Catch::Contains("fig3.1"));
  r = run_swarmloc("accuracy --network fig-3.1 --trials 2 --plugin gaussian --json");
  INFO(r.out);
  CHECK(r.code == 0);
}

// Every `swarmloc CMD SUB ...` a config comment or a doc recommends names commands that exist
// and gives the positionals they require.
TEST_CASE("Every command line in configs/ and docs/ names existing commands") {
  const fs::path src(SWARMLOC_SOURCE_DIR);
  std::vector<fs::path> files{src / "README.md"};
  for (const auto& top : {"configs", "docs", "apps", "udev", "deploy", "scenarios"}) {
    if (!fs::exists(src / top)) continue;
    for (const auto& e : fs::recursive_directory_iterator(src / top)) {
      const auto ext = e.path().extension();
      if (ext == ".md" || ext == ".yaml" || ext == ".yml" || ext == ".rules")
        files.push_back(e.path());
    }
  }
  const auto groups = subcommands("");
  const std::set<std::string> commands(groups.begin(), groups.end());
  // `swarmloc ...` in back-quotes (closed on the line), or a code line that is one (not its
  // output, "swarmloc dxl: ..."); up to a comment, pipe or redirection.
  const std::regex mention(
      "`swarmloc ([a-z][a-z-]*)((?:\\s[^`]*)?)`|^\\s*(?:\\$ )?swarmloc ([a-z][a-z-]*)(\\s.*)?$");
  std::set<std::string> checked;
  struct HelpCase {
    fs::path file;
    std::string args;
    std::vector<std::string> words;
  };
  std::vector<HelpCase> cases;
  for (const auto& f : files) {
    std::ifstream in(f);
    for (std::string line; std::getline(in, line);) {
      if (line.find("\\|") != std::string::npos) continue;  // a table cell's "a\|b" alternatives
      for (std::sregex_iterator it(line.begin(), line.end(), mention), end; it != end; ++it) {
        const bool quoted = (*it)[1].matched;
        const std::string command = (*it)[quoted ? 1 : 3];
        if (!commands.count(command)) continue;  // "swarmloc is", "swarmloc repository"
        std::string rest = (*it)[quoted ? 2 : 4];
        rest = rest.substr(0, rest.find_first_of("#|;&>"));
        // Words up to a placeholder (CMD, ..., …); optional parts in brackets dropped.
        rest = std::regex_replace(rest, std::regex("\\[[^\\]]*\\]"), " ");
        std::vector<std::string> words{command};
        std::istringstream ws(rest);
        for (std::string w; ws >> w;) {
          if (w.find("...") != std::string::npos || w.find("\xe2\x80\xa6") != std::string::npos ||
              std::regex_match(w, std::regex("[A-Z]{2,}")) || w.front() == '(' || w == "or")
            break;
          words.push_back(w);
        }
        // "--plugin NAME", "`estimate --config`": an option without its value would take
        // --help as one.
        while (words.size() > 1 && words.back().front() == '-') words.pop_back();
        std::string args;
        for (const auto& w : words) args += (args.empty() ? "" : " ") + w;
        if (!checked.insert(args).second) continue;
        cases.push_back({f, args, words});
      }
    }
  }
  // Each command's --help in its own process, four at a time (under the sanitizers one start
  // takes about a second, and the docs name well over a hundred command lines).
  std::vector<HelpRun> runs(cases.size());
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t k; (k = next++) < cases.size();) runs[k] = help_of(cases[k].words);
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < 4; ++t) pool.emplace_back(work);
  for (auto& t : pool) t.join();
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const auto& [f, args, words_given] = cases[k];
    const auto& r = runs[k];
    const auto& words = r.words;
    {
      {
        INFO(f.string() << ": swarmloc " << args << "\n" << r.out.substr(0, 600));
        CHECK(r.code == 0);
        // The command the help is for: "Usage: swarmloc camera [OPTIONS] SUBCOMMAND".
        std::smatch u;
        REQUIRE(std::regex_search(r.out, u, std::regex("Usage: swarmloc ([a-z -]*?) ?\\[")));
        std::istringstream ps(u[1].str());
        std::vector<std::string> path;
        for (std::string w; ps >> w;) path.push_back(w);
        // The words after the last word of that path that are neither options nor their values.
        std::size_t last = 0;
        for (std::size_t i = 0; i < words.size(); ++i)
          if (std::find(path.begin(), path.end(), words[i]) != path.end()) last = i;
        int loose = 0;
        bool options = false;
        for (std::size_t i = last + 1; i < words.size(); ++i) {
          if (words[i].front() == '-') options = true;
          if (words[i].front() != '-' && words[i - 1].front() != '-') ++loose;
        }
        const bool needs_command = r.out.find("[OPTIONS] SUBCOMMAND") != std::string::npos;
        if (needs_command) CHECK(loose == 0);  // a word where a command goes: not one
        // A full command line (options given) gives the positionals its command requires.
        const bool requires_positional =
            std::regex_search(r.out, std::regex("Positionals:\\n(  .*\\n)*  .*REQUIRED"));
        if (options && requires_positional && !needs_command) CHECK(loose > 0);
      }
    }
  }
  CHECK(checked.size() > 20);
}

TEST_CASE("swarmloc sim checks --out before the run and says how far it is when not on a tty") {
  const auto dir = temp_dir("sim-progress");
  write(dir / "file", "a file, not a directory\n");
  const auto t0 = std::chrono::steady_clock::now();
  auto r = run_swarmloc("sim --scenario fig-3.1 --out " + (dir / "file" / "report").string());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  INFO(r.out);
  CHECK(r.code == 2);
  CHECK_THAT(r.out, Catch::Contains("--out " + (dir / "file" / "report").string()));
  CHECK(s < 5.0);  // refused before the run, not after it

  // stderr is a file here: a line every --progress-interval seconds, with elapsed time and ETA.
  const auto p = swarmloc::test::spawn(
      {swarmloc::test::swarmloc_binary(), "sim", "--scenario", "thesis-5.3", "--subsample", "5",
       "--max-measurements", "4", "--threads", "1", "--json", "--progress-interval", "0.05",
       "--out", (dir / "a" / "b").string()},
      dir / "sim.out");
  swarmloc::test::finish(p);
  const std::string err = swarmloc::test::slurp(dir / "sim.out.err");
  INFO(err);
  CHECK_THAT(err, Catch::Matches("(swarmloc sim: +[0-9.]+ %  [0-9]+:[0-9]{2} elapsed, ETA "
                                 "(\\?|[0-9:]+)[^\\n]*\\n)+"));
  CHECK(fs::exists(dir / "a" / "b" / "report.json"));
  fs::remove_all(dir);
}

TEST_CASE("swarmloc sim on a terminal draws a bar with elapsed time and ETA") {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  REQUIRE(master >= 0);
  REQUIRE(::grantpt(master) == 0);
  REQUIRE(::unlockpt(master) == 0);
  const std::string slave = ::ptsname(master);
  const auto dir = temp_dir("sim-tty");
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, (dir / "out").c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, slave.c_str(), O_RDWR | O_NOCTTY, 0);
  std::vector<std::string> args{swarmloc::test::swarmloc_binary(),
                                "sim",
                                "--scenario",
                                "thesis-5.3",
                                "--subsample",
                                "5",
                                "--max-measurements",
                                "4",
                                "--threads",
                                "1"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  REQUIRE(::posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ) == 0);
  posix_spawn_file_actions_destroy(&fa);
  // Read the terminal while the run draws on it (a full pty buffer would block the child).
  std::string tty;
  int st = 0;
  for (bool done = false; !done;) {
    pollfd pfd{master, POLLIN, 0};
    if (::poll(&pfd, 1, 100) > 0 && (pfd.revents & POLLIN)) {
      char buf[4096];
      const ssize_t n = ::read(master, buf, sizeof buf);
      if (n > 0) tty.append(buf, static_cast<std::size_t>(n));
    }
    done = ::waitpid(pid, &st, WNOHANG) == pid;
  }
  ::close(master);
  INFO(tty);
  REQUIRE(WIFEXITED(st));
  CHECK(WEXITSTATUS(st) == 0);
  CHECK_THAT(tty, Catch::Contains("\r  [") && Catch::Contains(" elapsed, ETA "));
  fs::remove_all(dir);
}

TEST_CASE("swarmloc lidar read writes each reading as it is taken, also into a file") {
  const auto dir = temp_dir("lidar-lines");
  const auto p = swarmloc::test::spawn({swarmloc::test::swarmloc_binary(), "lidar", "--sim", "read",
                                        "--count", "40", "--rate", "10"},
                                       dir / "read.out");
  // The first readings reach the file while it still runs (40 readings at 10 Hz take 4 s):
  // wait for five of them, up to 3 s, for a start that is slow under the sanitizers.
  std::string early;
  for (int i = 0; i < 30 && std::count(early.begin(), early.end(), '\n') < 5; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    early = swarmloc::test::slurp(dir / "read.out");
  }
  CHECK(::waitpid(p.pid, nullptr, WNOHANG) == 0);
  INFO(early);
  CHECK(std::count(early.begin(), early.end(), '\n') >= 5);
  CHECK_THAT(early, Catch::Contains(" cm "));
  int st = 0;
  REQUIRE(::waitpid(p.pid, &st, 0) == p.pid);
  CHECK(WEXITSTATUS(st) == 0);
  fs::remove_all(dir);
}
