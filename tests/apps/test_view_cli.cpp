// `--view` on the real executable: its option errors, and the browser view end to end:
// `swarmloc sim --view` on the small swarm, paced to the wall clock, loaded by headless
// Chromium. The page's DOM must show every unit, each with a published pose at that pose (to
// 1 mm, checked against the poses in the base's own log), and update while open; a screenshot
// is taken (SWARMLOC_VIEW_SCREENSHOT=FILE keeps it). Without Chromium the test says so (WARN)
// and checks nothing of the page.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <thread>
#include <utility>
#include <vector>

#include "apps/process.hpp"
#include "support/http_client.hpp"
#include "support/unreachable_port.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

namespace {

std::string chromium() {
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
    if (fs::exists(p)) return p;
  return {};
}

// `chromium --headless ARGS URL`, its stdout; as root (CI) Chromium needs --no-sandbox. Its
// output goes to a file, not a pipe: a helper process Chromium leaves behind may hold a pipe
// open for ever. `timeout`: Chromium's own --timeout runs on its virtual time, which a page
// whose server went away (it retries its event stream) never lets run out.
std::string run_chromium(const std::string& bin, const std::string& args, const std::string& url,
                         const fs::path& dir) {
  const fs::path out = dir / "chromium.out";
  const std::string cmd =
      "timeout -k 5 30 " + bin + " --headless=new --no-sandbox --disable-gpu --no-first-run " +
      "--user-data-dir=" + (dir / "chromium-profile").string() + " " + args + " '" + url + "' >" +
      out.string() + " 2>" + (dir / "chromium.err").string() + " </dev/null";
  const int rc = std::system(cmd.c_str());
  INFO(cmd << ": " << swarmloc::test::slurp(dir / "chromium.err").substr(0, 2000));
  CHECK(rc == 0);
  return swarmloc::test::slurp(out);
}

struct ShownUnit {
  double x = 0, y = 0;
  std::uint64_t pose_seq = 0;
};

// The units the page drew, from their data attributes (what the base published, unrounded).
std::map<std::string, ShownUnit> units_in(const std::string& dom) {
  std::map<std::string, ShownUnit> out;
  static const std::regex g(
      R"re(<g class="unit" data-id="([^"]+)" data-x="([^"]+)" data-y="([^"]+)" data-t="[^"]*" )re"
      R"re(data-pose-seq="([0-9]+)")re");
  for (auto it = std::sregex_iterator(dom.begin(), dom.end(), g); it != std::sregex_iterator();
       ++it)
    out[(*it)[1].str()] = {std::stod((*it)[2].str()), std::stod((*it)[3].str()),
                           std::stoull((*it)[4].str())};
  return out;
}

// How many units the page drew (with a pose or not).
std::size_t ids_in(const std::string& dom) {
  static const std::regex g(R"re(<g class="unit" data-id="[A-Za-z0-9_.-]+")re");
  return static_cast<std::size_t>(
      std::distance(std::sregex_iterator(dom.begin(), dom.end(), g), std::sregex_iterator()));
}

// How many snapshots the page drew (the floor's data-updates), -1 for none found.
long long updates_of(const std::string& dom) {
  static const std::regex s(R"re(<svg id="floor" data-seq="[0-9]+" data-updates="([0-9]+)")re");
  std::smatch m;
  return std::regex_search(dom, m, s) ? std::stoll(m[1].str()) : -1;
}

}  // namespace

TEST_CASE("view in a browser: sim --view shows every unit where the base published it, live") {
  const std::string bin = chromium();
  if (bin.empty()) {
    WARN(
        "chromium not found (apt-get install chromium, or scripts/install-deps): the browser "
        "view test checks nothing");
    return;
  }
  const fs::path dir =
      fs::temp_directory_path() / ("swarmloc_view_browser_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // swarm-small (six units, two known) paced to the wall clock, its 30 s made 120 so that it
  // outlasts a slow machine's Chromium; ended (SIGKILL) once the page was read: its log is
  // written record by record.
  std::string yaml =
      swarmloc::test::slurp(std::string(SWARMLOC_SOURCE_DIR) + "/tests/data/swarm-small.yaml");
  const auto at = yaml.find("duration_s: 30");
  REQUIRE(at != std::string::npos);
  yaml.replace(at, 14, "duration_s: 120");
  const std::string scenario = (dir / "swarm-small-long.yaml").string();
  std::ofstream(scenario) << yaml;
  auto sim = swarmloc::test::spawn(
      {swarmloc::test::swarmloc_binary(), "sim", "--scenario", scenario, "--realtime", "--view",
       "127.0.0.1:0", "--out", (dir / "out").string(), "--json"},
      dir / "sim.out");
  // The address it serves on, from its stderr line.
  std::string url;
  const std::regex line(R"re(view on (http://127\.0\.0\.1:([0-9]+)/))re");
  int port = 0;
  for (int i = 0; i < 200 && url.empty(); ++i) {
    std::smatch m;
    const std::string err = swarmloc::test::slurp(dir / "sim.out.err");
    if (std::regex_search(err, m, line)) {
      url = m[1].str();
      port = std::stoi(m[2].str());
    } else {
      std::this_thread::sleep_for(50ms);
    }
  }
  REQUIRE_FALSE(url.empty());
  // Until the base has published the two known units and an estimate of an unknown one (the
  // tracker needs several seconds of readings; in 30 s it resolves five of the six).
  const auto published = [port] {
    const std::string a =
        swarmloc::test::fetch(port, swarmloc::test::request("GET", "/snapshot.json"), 1000ms);
    const auto j = json::parse(swarmloc::test::body_of(a), nullptr, false);
    if (!j.is_object()) return std::size_t{0};
    return static_cast<std::size_t>(
        std::count_if(j["units"].begin(), j["units"].end(), [](const json& u) {
          return u["pose"].is_object() && u["pose"].value("published", false);
        }));
  };
  std::size_t before = 0;
  const auto until = std::chrono::steady_clock::now() + 25s;
  while ((before = published()) < 3 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(100ms);
  REQUIRE(before >= 3);

  // The DOM once the page drew 6 snapshots from its event stream (?frames=6 then closes it,
  // so Chromium's virtual time runs out), then a screenshot after 10.
  const std::string budget = "--virtual-time-budget=2000 --timeout=20000 ";
  const std::string dom = run_chromium(bin, budget + "--dump-dom", url + "?frames=6", dir);
  const fs::path png = dir / "view.png";
  (void)run_chromium(
      bin, budget + "--window-size=1280,800 --hide-scrollbars --screenshot=" + png.string(),
      url + "?frames=10", dir);
  swarmloc::test::kill_hard(sim);
  INFO("DOM: " << dom.substr(0, 3000));
  // Every unit of base.yaml is on the floor; those with a published pose at it.
  CHECK(ids_in(dom) == 6);
  const auto shown = units_in(dom);
  CHECK(shown.size() >= before);
  // It updates: the page drew several snapshots while it was open, each unit's panel with them.
  CHECK(updates_of(dom) == 6);
  CHECK(dom.find("id=\"unit-U01\"") != std::string::npos);
  CHECK(dom.find("class=\"tag known\"") != std::string::npos);

  // Each position shown is the pose of that number in the base's log, to 1 mm.
  std::map<std::uint64_t, json> sent;  // pose seq -> message
  std::ifstream log(dir / "out" / "log.jsonl");
  REQUIRE(log.good());
  for (std::string l; std::getline(log, l);) {
    const auto r = json::parse(l, nullptr, false);  // the last line may be torn: skipped
    if (r.is_object() && r.value("type", "") == "tx" && r["msg"].value("kind", "") == "pose")
      sent[r["msg"]["seq"].get<std::uint64_t>()] = r["msg"];
  }
  REQUIRE_FALSE(sent.empty());
  for (const auto& [id, u] : shown) {
    INFO(id << " pose #" << u.pose_seq);
    const auto f = sent.find(u.pose_seq);
    REQUIRE(f != sent.end());
    CHECK(f->second["unit"] == id);
    CHECK(std::abs(f->second["x"].get<double>() - u.x) < 1.0);
    CHECK(std::abs(f->second["y"].get<double>() - u.y) < 1.0);
  }
  REQUIRE(fs::exists(png));
  CHECK(fs::file_size(png) > 10000);
  if (const char* keep = std::getenv("SWARMLOC_VIEW_SCREENSHOT"))
    fs::copy_file(png, keep, fs::copy_options::overwrite_existing);
  fs::remove_all(dir);
}

TEST_CASE("view options: a bad address, port or token file is a usage error naming the option") {
  const fs::path dir =
      fs::temp_directory_path() / ("swarmloc_view_cli_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    std::ofstream b(dir / "base.yaml");
    b << "swarm: v\ntransport: {kind: mqtt, host: 127.0.0.1, port: 1}\nunits:\n"
         "  - {id: S1, known: true, pose: [0, 0, 0], targets: [S2]}\n"
         "  - {id: S2, targets: [S1]}\n";
  }
  const std::string log = std::string(SWARMLOC_SOURCE_DIR) + "/tests/data/swarm-small.log.jsonl";
  const std::string base = "base --config " + (dir / "base.yaml").string();
  const swarmloc::test::UnreachablePort busy(true);  // a port something listens on already
  const std::string in_use = "127.0.0.1:" + std::to_string(busy.port());
  const std::vector<std::pair<std::string, std::string>> cases{
      {"sim --scenario fig-3.1 --view 8080", "--view '8080': no port"},
      {"sim --scenario fig-3.1 --view 127.0.0.1:99999", "--view '127.0.0.1:99999': the port"},
      {"sim --scenario fig-3.1 --view ::1:8080", "--view '::1:8080': an IPv6 address"},
      {"sim --scenario fig-3.1 --view " + in_use, "--view: cannot listen on " + in_use},
      {"sim --scenario thesis-5.1 --view 127.0.0.1:0", "--view: scenario thesis-5.1 runs"},
      {"replay --log " + log + " --view-token-file /nonexistent", "--view-token-file: needs"},
      {"replay --log " + log + " --view 127.0.0.1:0 --view-token-file /nonexistent/token",
       "--view-token-file '/nonexistent/token': cannot read"},
      {base + " --view nope", "--view 'nope': no port"},
  };
  for (const auto& [args, says] : cases) {
    INFO(args);
    const auto r = swarmloc::test::run_swarmloc(args);
    INFO(r.out);
    CHECK(r.code == 2);
    CHECK(r.out.find(says) != std::string::npos);
  }
  fs::remove_all(dir);
}
