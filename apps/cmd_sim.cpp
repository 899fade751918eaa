// `swarmloc sim --scenario NAME|FILE [--out DIR] [--seed N] [--json] [--realtime] [--plugin P]`:
// the project's main job. Builds the scenario's world, gives every unit simulated
// devices behind the HAL mocks, runs the real drivers, detector, controller, unit runtime,
// in-process transport and base station with the estimator plugin, and writes the report
// (report.json, CSVs, SVG plots, the Table 5.4-style table) to --out. `--faults FILE` injects
// faults at simulated times on top of the scenario's `faults:` (docs/reliability.md).
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <thread>

#include "build_info.hpp"
#include "cli.hpp"
#include "swarmloc/harness/harness.hpp"
#include "swarmloc/plugin_host/plugin.hpp"
#include "swarmloc/sim/faults.hpp"
#include "swarmloc/sim/report.hpp"
#include "swarmloc/sim/scenario.hpp"
#include "swarmloc/timesync/swarm_time.hpp"
#include "view_cli.hpp"

namespace swarmloc::app {

namespace {

constexpr const char* kCmd = "sim";

struct SimOptions {
  std::string scenario;
  std::string out;
  long long seed = -1;
  bool json = false;
  bool realtime = false;
  std::string plugin;  // empty: the scenario's estimator (else gaussian)
  std::string params;  // empty: the chosen plugin's params from the scenario, else {}
  int subsample = 1;
  int max_measurements = 0;
  int threads = 0;
  bool verbose = false;
  std::string faults;                         // --faults FILE: added to the scenario's `faults:`
  bool no_scenario_faults = false;            // --no-scenario-faults: the file's list replaces them
  std::string camera_latency = "calibrated";  // --camera-latency
  bool ideal_deployment =
      false;  // --ideal-deployment: one clock, no network (sim::DeploymentSpec::ideal)
  double progress_interval_s = 5;  // --progress-interval: stderr not a terminal, 0 = none
  ViewCliOptions view;
};

// Where scenario names are looked up: $SWARMLOC_SCENARIO_PATH, ./scenarios, the source tree,
// the install tree.
std::vector<std::filesystem::path> scenario_dirs() {
  std::vector<std::filesystem::path> dirs;
  if (const char* env = std::getenv("SWARMLOC_SCENARIO_PATH")) {
    std::string s = env;
    for (std::size_t start = 0;;) {
      const auto colon = s.find(':', start);
      if (colon > start) dirs.emplace_back(s.substr(start, colon - start));
      if (colon == std::string::npos) break;
      start = colon + 1;
    }
  }
  dirs.emplace_back("scenarios");
  dirs.emplace_back(std::filesystem::path(SWARMLOC_SOURCE_DIR) / "scenarios");
#ifdef SWARMLOC_DATA_DIR
  dirs.emplace_back(std::filesystem::path(SWARMLOC_DATA_DIR) / "scenarios");
#endif
  return dirs;
}

// The scenario with the run's fault choices applied; exits on a usage error.
sim::Scenario load_scenario(const SimOptions& o) {
  auto scenario = sim::find_scenario(o.scenario, scenario_dirs());
  if (!scenario) {
    print_error(o.json, kCmd, scenario.error());
    exit_with(kExitUsage);
  }
  if (o.no_scenario_faults) scenario->faults.clear();
  if (!o.faults.empty()) {
    auto extra = sim::load_faults(o.faults);
    if (!extra) {
      print_error(o.json, kCmd, extra.error());
      exit_with(kExitUsage);
    }
    scenario->faults.insert(scenario->faults.end(), extra->begin(), extra->end());
  }
  if (!scenario->swarm &&
      !scenario->faults.empty()) {  // swarm unit ids exist once the world is built
    std::vector<std::string> ids;
    for (const auto& u : scenario->units) ids.push_back(u.id);
    if (auto s = sim::check_fault_units(scenario->faults, ids); !s) {
      print_error(o.json, kCmd, s.error());
      exit_with(kExitUsage);
    }
  }
  return std::move(*scenario);
}

harness::RunOptions run_options(const SimOptions& o) {
  harness::RunOptions ro;
  if (o.seed >= 0) ro.seed = static_cast<std::uint64_t>(o.seed);
  ro.plugin = o.plugin;
  ro.plugin_params = o.params;
  ro.realtime = o.realtime;
  ro.camera_latency_calibrated = o.camera_latency == "calibrated";
  ro.subsample = o.subsample;
  ro.max_measurements = o.max_measurements;
  ro.threads = o.threads;
  if (o.ideal_deployment) ro.deployment = sim::DeploymentSpec::ideal();
  if (o.verbose) ro.log = runtime::stderr_sink(runtime::LogLevel::info);
  return ro;
}

std::string file_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// `s` as one word of a POSIX shell command line.
std::string shell_word(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                        "0123456789_./:=,+-") == std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// report.json's "provenance": what reproduces the run from the report alone (the scenario and
// fault files are copied in, so an edited or absent file does not lose the run).
nlohmann::json provenance(const SimOptions& o, const sim::Scenario& sc,
                          const harness::RunOptions& ro) {
  const auto est = harness::resolve_estimator(sc, ro);
  const std::uint64_t seed = ro.seed.value_or(sc.seed);
  auto params = nlohmann::json::parse(est.params_json, nullptr, false);
  std::string command =
      fmt::format("swarmloc sim --scenario {} --seed {} --plugin {} --params {}",
                  shell_word(o.scenario), seed, shell_word(est.plugin), shell_word(params.dump()));
  if (o.subsample != 1) command += fmt::format(" --subsample {}", o.subsample);
  if (o.max_measurements) command += fmt::format(" --max-measurements {}", o.max_measurements);
  if (!o.faults.empty()) command += " --faults " + shell_word(o.faults);
  if (o.no_scenario_faults) command += " --no-scenario-faults";
  if (o.camera_latency != "calibrated") command += " --camera-latency " + o.camera_latency;
  if (o.ideal_deployment) command += " --ideal-deployment";
  nlohmann::json j{
      {"swarmloc_version", version()},
      {"git_commit", git_commit()},
      {"command", command},
      {"scenario_file", std::filesystem::absolute(sc.file).string()},
      {"scenario_yaml", file_text(sc.file)},
      {"seed", seed},
      {"plugin", est.plugin},
      {"params", params},
      {"subsample", o.subsample},
      {"max_measurements", o.max_measurements},
      {"threads", ro.threads},
      {"faults_file", o.faults.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.faults)},
      {"scenario_faults", !o.no_scenario_faults},
      {"camera_latency", o.camera_latency},
      {"deployment", o.ideal_deployment ? "ideal" : "scenario"}};
  if (!o.faults.empty()) j["faults_yaml"] = file_text(o.faults);
  return j;
}

// "1:05" or "1:02:05" for a duration in seconds.
std::string clock_time(double s) {
  const auto t = static_cast<long long>(std::max(0.0, s) + 0.5);
  if (t >= 3600) return fmt::format("{}:{:02}:{:02}", t / 3600, t / 60 % 60, t % 60);
  return fmt::format("{}:{:02}", t / 60, t % 60);
}

// The run's progress on stderr with elapsed time and ETA (elapsed scaled by the fraction left):
// a bar redrawn in place on a terminal; otherwise, for a log or CI, one line every `interval_s`
// of wall time from a thread of its own, so a long step between two reports still shows.
class Progress {
 public:
  Progress(bool tty, double interval_s) : tty_(tty) {
    if (!tty_ && interval_s > 0)
      thread_ = std::thread([this, interval_s] { print_lines(interval_s); });
  }
  ~Progress() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    if (thread_.joinable()) thread_.join();
    if (tty_ && drawn_) fmt::print(stderr, "\n");
  }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // For harness::RunOptions::progress (called from the trial threads).
  void report(double f, const std::string& what) {
    std::lock_guard lock(mutex_);
    fraction_ = std::clamp(f, 0.0, 1.0);
    what_ = what;
    if (!tty_) return;
    const int width = 30;
    const int fill = static_cast<int>(fraction_ * width);
    fmt::print(stderr, "\r  [{}{}] {:5.1f} %  {}  {:<32}",
               std::string(static_cast<std::size_t>(fill), '#'),
               std::string(static_cast<std::size_t>(width - fill), '.'), 100 * fraction_, times(),
               what_.substr(0, 32));
    std::fflush(stderr);
    drawn_ = true;
  }

 private:
  // "0:42 elapsed, ETA 1:05" (no ETA before the first percent: it would be noise).
  std::string times() const {
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const std::string eta =
        fraction_ >= 0.01 ? clock_time(elapsed * (1 - fraction_) / fraction_) : "?";
    return fmt::format("{} elapsed, ETA {}", clock_time(elapsed), eta);
  }
  void print_lines(double interval_s) {
    std::unique_lock lock(mutex_);
    const auto period = std::chrono::duration<double>(interval_s);
    while (!wake_.wait_for(lock, period, [this] { return stop_; })) {
      fmt::print(stderr, "swarmloc sim: {:5.1f} %  {}{}\n", 100 * fraction_, times(),
                 what_.empty() ? "" : "  (" + what_ + ")");
      std::fflush(stderr);
    }
  }

  using Clock = std::chrono::steady_clock;
  const bool tty_;
  const Clock::time_point start_ = Clock::now();
  std::mutex mutex_;
  std::condition_variable wake_;
  double fraction_ = 0;
  std::string what_;
  bool stop_ = false;
  bool drawn_ = false;
  std::thread thread_;
};

// The estimator plugin the run will use, loaded once before the run: a plugin that cannot be
// found or refuses its params is a usage error, as in `estimate`, `accuracy` and `base`.
void check_plugin(const SimOptions& o, const sim::Scenario& scenario,
                  const harness::RunOptions& ro) {
  const auto chosen = harness::resolve_estimator(scenario, ro);
  auto est = plugin_host::Estimator::open(chosen.plugin, chosen.params_json);
  if (est) return;
  hal::Error e = est.error();
  if (scenario.estimator && o.plugin.empty() && o.params.empty())
    e.with_context(scenario.file.string() + ": estimator");  // not typed: say where it is from
  print_error(o.json, kCmd, e);
  exit_with(kExitUsage);
}

void print_faults(const nlohmann::json& faults) {
  fmt::print("faults:\n");
  for (const auto& f : faults) {
    const std::string what =
        fmt::format("{} {} {}", f.value("unit", ""), f.value("device", ""), f.value("kind", ""));
    if (!f.value("injected", false)) {
      fmt::print("  {:>7.2f} s  {:<28} not reached (the run ended first)\n", f.value("at_s", 0.0),
                 what);
    } else if (f["recovered_s"].is_null()) {
      fmt::print("  {:>7.2f} s  {:<28} NOT RECOVERED by the end of the run\n",
                 f.value("injected_s", 0.0), what);
    } else {
      fmt::print(
          "  {:>7.2f} s  {:<28} recovered after {:.2f} s, {} images dropped, base: {} missing, {} "
          "duplicates ({})\n",
          f.value("injected_s", 0.0), what, f.value("recovery_s", 0.0),
          f.value("images_dropped", 0), f.value("base_missing", 0), f.value("base_duplicates", 0),
          f.value("mechanism", ""));
    }
  }
}

void print_text(const SimOptions& o, const sim::Scenario& scenario,
                const harness::RunSummary& summary, double wall, const sim::Report& report,
                const std::vector<std::filesystem::path>& files) {
  const auto j = nlohmann::json::parse(report.metrics_json(), nullptr, false);
  fmt::print(
      "scenario {}: {:.0f} s simulated in {:.1f} s wall, {} measurements through the stack ({} "
      "frames)\n",
      scenario.name, summary.simulated_s, wall, summary.measurements, summary.frames);
  if (j.is_object() && j.contains("metrics"))
    for (const auto& [k, v] : j["metrics"].items())
      if (k != "measurements" && k != "frames" && k != "simulated_s" && k != "wall_s" &&
          k != "faults")
        fmt::print("  {:<28} {}\n", k, v.dump());
  if (j.is_object() && j.contains("metrics") && j["metrics"].contains("faults"))
    print_faults(j["metrics"]["faults"]);
  if (!o.out.empty()) {
    fmt::print("report: {}\n", (std::filesystem::absolute(o.out) / "report.json").string());
    for (const auto& f : files)
      if (f.extension() == ".svg" || f.extension() == ".png" || f.extension() == ".txt")
        fmt::print("  plot/table: {}\n", f.string());
  } else {
    fmt::print("(no --out DIR given: no report or plots written)\n");
  }
}

// What the simulator knows beyond the base station: the truth, and each unit runtime's state.
view::SnapshotExtras sim_extras(harness::Harness& h) {
  view::SnapshotExtras ex;
  ex.source = "sim";
  ex.now_s = timesync::seconds_of(h.world().clock().now());  // the base's clock is the world's
  auto truth = harness::truth_of(h.world());
  ex.truth_units = std::move(truth.units);
  ex.truth_landmarks = std::move(truth.landmarks);
  for (const auto& id : h.unit_ids()) {
    const auto& rt = h.runtime(id);
    const auto& st = rt.stats();
    ex.runtime[id] = {{"state", std::string(runtime::to_string(rt.state()))},
                      {"time", std::string(timesync::to_string(rt.sync_state()))},
                      {"frames", st.frames},
                      {"detections", st.detections},
                      {"measurements", st.measurements},
                      {"dropped", st.measurements_dropped},
                      {"unsynced", st.measurements_unsynced},
                      {"not_scheduled", st.lidar_not_scheduled},
                      {"targets_done", st.targets_completed},
                      {"timed_out", st.targets_timed_out},
                      {"device_errors", st.device_errors}};
  }
  return ex;
}

// --view: the swarm and network experiments run one base station's loop to watch; the
// others are batches of independent trials, each with a base station of its own.
std::shared_ptr<ViewFeed> start_view(const SimOptions& o, const sim::Scenario& scenario,
                                     harness::RunOptions& ro) {
  if (o.view.address.empty()) return nullptr;
  const auto kind = scenario.experiment.kind;
  if (kind != sim::ExperimentKind::network && kind != sim::ExperimentKind::swarm) {
    print_error(o.json, kCmd, "invalid_argument",
                fmt::format("--view: scenario {} runs independent trials, each with its own base "
                            "station; the view watches the swarm and network experiments",
                            scenario.name));
    exit_with(kExitUsage);
  }
  std::shared_ptr<ViewFeed> feed = ViewFeed::start(o.view, kCmd, o.json);
  ro.on_step = [feed](harness::Harness& h) {
    if (feed->due()) feed->publish(h.base(), sim_extras(h));
  };
  return feed;
}

void run(const SimOptions& o) {
  const sim::Scenario scenario = load_scenario(o);
  harness::RunOptions ro = run_options(o);
  check_out_dir(kCmd, o.json, o.out);
  check_plugin(o, scenario, ro);
  const auto viewer = start_view(o, scenario, ro);
  const bool tty = isatty(STDERR_FILENO) != 0 && !o.json;
  if (tty) fmt::print(stderr, "swarmloc sim: {} - {}\n", scenario.name, scenario.description);
  // The base station's log, for `swarmloc replay` and `compare` (one base station's loop:
  // the network and swarm experiments).
  const auto kind = scenario.experiment.kind;
  if (!o.out.empty() &&
      (kind == sim::ExperimentKind::network || kind == sim::ExperimentKind::swarm))
    ro.record = std::filesystem::path(o.out) / "log.jsonl";
  sim::Report report(scenario.name);
  report.set_provenance(provenance(o, scenario, ro));
  const auto wall0 = std::chrono::steady_clock::now();
  auto summary = [&] {
    Progress progress(tty, o.progress_interval_s);
    ro.progress = [&progress](double f, const std::string& what) { progress.report(f, what); };
    return harness::run_scenario(scenario, ro, report);
  }();
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (!summary) {
    print_error(o.json, kCmd, summary.error());
    exit_with(kExitFailure);
  }
  report.set_metric("wall_s", wall);
  std::vector<std::filesystem::path> files;
  if (!o.out.empty()) {
    auto w = report.write(o.out);
    if (!w) {
      print_error(o.json, kCmd, w.error());
      exit_with(kExitFailure);
    }
    files = std::move(w).value();
  }
  if (o.json) {
    auto j = nlohmann::json::parse(report.metrics_json(), nullptr, false);
    if (!o.out.empty()) j["out"] = std::filesystem::absolute(o.out).string();
    print_json(j);
    return;
  }
  print_text(o, scenario, *summary, wall, report, files);
}

}  // namespace

void register_sim(CLI::App& root) {
  auto o = std::make_shared<SimOptions>();
  auto* cmd = root.add_subcommand(
      kCmd, "Run a scenario on simulated hardware through the whole stack (the main job)");
  cmd->add_option("--scenario", o->scenario, "Scenario name (scenarios/<name>.yaml) or file")
      ->required();
  cmd->add_option("--out", o->out, "Directory for report.json, CSVs and plots");
  cmd->add_option("--seed", o->seed, "Random seed (default: the scenario's)")
      ->check(whole_number(0, kMaxSeed))
      ->default_str("");
  cmd->add_flag("--json", o->json, "Print the report.json metrics on stdout");
  cmd->add_flag("--realtime", o->realtime, "Pace simulated time to the wall clock");
  cmd->add_option("--plugin", o->plugin,
                  "Estimator plugin of the base station (gaussian, joint, tracker, ...; default: "
                  "the scenario's estimator, else gaussian)");
  cmd->add_option(
      "--params", o->params,
      "Estimator parameters as a JSON object (default: the scenario's, for its plugin)");
  cmd->add_option("--subsample", o->subsample,
                  "Keep every n-th grid position/trial (quick looks, tests)")
      ->check(whole_number(1, 1000000));
  cmd->add_option("--max-measurements", o->max_measurements,
                  "Cap measurements per position/pair (quick looks, tests)")
      ->check(whole_number(0, 1000000000));
  cmd->add_option("--threads", o->threads,
                  "Worker threads: a scenario's independent trials, else one run's frame rows and "
                  "detector particles; the results are the same for any count (default: all "
                  "cores)")
      ->check(whole_number(0, 4096));
  cmd->add_option("--faults", o->faults,
                  "YAML file with a 'faults:' list, added to the scenario's (docs/simulator.md, "
                  "docs/reliability.md)");
  cmd->add_option(
         "--camera-latency", o->camera_latency,
         "calibrated: each unit's camera.latency_ms is its camera's true stamp delay, as after "
         "`swarmloc camera latency`; uncalibrated: absent, the runtime believes uvcvideo's "
         "start-of-exposure "
         "flag (the frames are then read an exposure plus the camera latency late)")
      ->check(CLI::IsMember({"calibrated", "uncalibrated"}))
      ->capture_default_str();
  cmd->add_flag("--ideal-deployment", o->ideal_deployment,
                "One clock for every unit and the base, no network delay (the test rig; for "
                "comparison with the "
                "scenario's `deployment:`, which by default models separate machines)");
  cmd->add_flag("--no-scenario-faults", o->no_scenario_faults,
                "Ignore the scenario's own 'faults:' (with --faults: replace them)");
  cmd->add_option("--progress-interval", o->progress_interval_s,
                  "Seconds between progress lines on stderr when it is not a terminal (0: none)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("-v,--verbose", o->verbose,
                "Log every unit's and the base station's transitions on stderr");
  add_view_options(cmd, o->view);
  cmd->callback([o] { run(*o); });
}

}  // namespace swarmloc::app
