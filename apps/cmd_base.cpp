// `swarmloc base --config base.yaml`: the base station on a real broker: collects
// measurements with sequence accounting, runs the configured estimator plugin at its rate,
// publishes poses and the LiDAR schedule.
#include <fmt/format.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <memory>

#include "broker_watch.hpp"
#include "build_info.hpp"
#include "cli.hpp"
#include "signals.hpp"
#include "swarmloc/base/base_station.hpp"
#include "swarmloc/hal/linux/kernel_clock.hpp"
#include "swarmloc/record/recording_transport.hpp"
#include "swarmloc/timesync/swarm_time.hpp"
#include "swarmloc/transport/mqtt.hpp"
#include "view_cli.hpp"

namespace swarmloc::app {

namespace {

constexpr const char* kCmd = "base";

// Logs rejected messages as they happen (a spoofing unit or a stray one shows in the log, not
// only in the final statistics), at most once a second per reason.
class RejectionLog {
 public:
  void check(const transport::TransportStats& ts, const base::BaseStats& bs,
             const runtime::LogSink& log, bool now_anyway = false) {
    const auto now = std::chrono::steady_clock::now();
    if (!now_anyway && now - last_ < std::chrono::seconds(1)) return;
    if (ts.spoofed > spoofed_)
      log(runtime::LogLevel::warn, "base",
          fmt::format("dropped {} payload(s) whose unit is not their topic's ({} in all): {}",
                      ts.spoofed - spoofed_, ts.spoofed, ts.last_rejection));
    if (ts.rejected - ts.spoofed > invalid_)
      log(runtime::LogLevel::warn, "base",
          fmt::format("dropped {} invalid payload(s) ({} in all), newest: {}",
                      ts.rejected - ts.spoofed - invalid_, ts.rejected - ts.spoofed,
                      ts.last_rejection));
    if (bs.unknown_unit > unknown_)
      log(runtime::LogLevel::warn, "base",
          fmt::format("dropped {} measurement(s) from units not in the config ({} in all)",
                      bs.unknown_unit - unknown_, bs.unknown_unit));
    spoofed_ = ts.spoofed;
    invalid_ = ts.rejected - ts.spoofed;
    unknown_ = bs.unknown_unit;
    last_ = now;
  }

 private:
  std::uint64_t spoofed_ = 0, invalid_ = 0, unknown_ = 0;
  std::chrono::steady_clock::time_point last_{};
};

// `time: {source: system}`: the base's swarm time is only as good as the realtime clock's
// discipline. Says so when the kernel reports it unsynchronized or looser than max_error_ms
// (the units then refuse to measure, so the base must say why nothing arrives).
class SystemTimeWatch {
 public:
  explicit SystemTimeWatch(double max_error_ms) : max_error_ms_(max_error_ms) {}
  void check(const runtime::LogSink& log, bool now_anyway = false) {
    const auto now = std::chrono::steady_clock::now();
    if (!now_anyway && now - last_ < std::chrono::seconds(30)) return;
    last_ = now;
    auto s = hal::sys::read_kernel_clock_status();
    if (!s)
      log(runtime::LogLevel::warn, "base", "time.source system: " + s.error().describe());
    else if (!s->synchronized)
      log(runtime::LogLevel::warn, "base",
          "time.source system: the kernel reports the realtime clock unsynchronized (is "
          "chrony/ntpd/phc2sys running?)");
    else if (s->max_error_s * 1e3 > max_error_ms_)
      log(runtime::LogLevel::warn, "base",
          fmt::format(
              "time.source system: realtime clock max error {:.1f} ms > time.max_error_ms {:.1f}",
              s->max_error_s * 1e3, max_error_ms_));
  }

 private:
  double max_error_ms_;
  std::chrono::steady_clock::time_point last_{};
};

struct BaseOptions {
  std::string config;
  std::optional<std::string> plugin, params;
  double duration_s = 0;
  bool json = false;
  bool quiet = false;
  std::string record;  // --record FILE: the base station's log (docs/replay.md)
  ViewCliOptions view;
};

// base.yaml with the command line's estimator choice; exits on a usage error.
base::BaseConfig load_config(const BaseOptions& o) {
  auto cfg = base::load_base_config(o.config);
  if (!cfg) {
    print_error(o.json, kCmd, cfg.error());
    exit_with(kExitUsage);
  }
  auto sel = plugin_host::override_selection(cfg->estimator, o.plugin, o.params);
  if (!sel) {
    print_error(o.json, kCmd, sel.error());
    exit_with(kExitUsage);
  }
  cfg->estimator = *sel;
  return std::move(*cfg);
}

// The base's MQTT client settings, receive stamps on `clock`.
transport::MqttConfig mqtt_config(const BaseOptions& o, const base::BaseConfig& cfg,
                                  hal::Clock& clock) {
  transport::MqttConfig mc;
  mc.client_id = "base";
  mc.swarm = cfg.swarm;
  mc.inbox_capacity = 1 << 16;
  mc.receive_clock = &clock;
  // Broker, credentials and TLS files (docs/security.md): a missing or unreadable file is named
  // with its key.
  if (auto s = cfg.transport.apply(std::filesystem::path(o.config).parent_path(), o.config, mc);
      !s) {
    print_error(o.json, kCmd, s.error());
    exit_with(kExitUsage);
  }
  return mc;
}

// The end-of-run statistics (`--json`, and the error's details when the broker was never reached).
nlohmann::json run_summary(const base::BaseConfig& cfg, const base::BaseStation& station,
                           const transport::TransportStats& ts, hal::Clock& clock) {
  nlohmann::json units = nlohmann::json::object();
  for (const auto& u : cfg.units) {
    const auto s = station.sequences().stats(u.id, transport::MessageKind::measurement);
    units[u.id] = {{"accepted", s.accepted},       {"duplicates", s.duplicates},
                   {"missing", s.missing},         {"late", s.late},
                   {"restarts", s.restarts},       {"epoch", s.epoch},
                   {"implausible", s.implausible}, {"resyncs", s.resyncs},
                   {"abandoned", s.abandoned},     {"interleaved", s.interleaved}};
    const auto& full = station.stats().window_full_by_unit;
    const auto lost = full.find(u.id);
    units[u.id]["window_full"] = lost == full.end() ? 0 : lost->second;
    const auto& sync = station.time_server().units();
    if (auto f = sync.find(u.id); f != sync.end())
      units[u.id]["time_sync"] = view::sync_json(f->second, timesync::seconds_of(clock.now()));
  }
  const auto& st = station.stats();
  // Dropped before the window, per reason (docs/security.md): payloads that fail validation,
  // payloads whose unit is not their topic's (a unit speaking for another), units not in base.yaml.
  const nlohmann::json rejected{{"invalid", ts.rejected - ts.spoofed},
                                {"spoofed", ts.spoofed},
                                {"unknown_unit", st.unknown_unit}};
  nlohmann::json j{{"received", st.received},
                   {"accepted", st.accepted},
                   {"duplicates", st.duplicates},
                   {"stale", st.stale},
                   {"interleaved", st.interleaved},
                   {"implausible", st.implausible},
                   {"future", st.future},
                   {"too_old", st.too_old},
                   {"unknown_unit", st.unknown_unit},
                   {"unknown_target", st.unknown_target},
                   {"window_full", st.window_full},
                   {"solves", st.solves},
                   {"poses_published", st.poses_published},
                   {"non_finite", st.non_finite},
                   {"schedules_published", st.schedules_published},
                   {"connected", ts.connects > 0},
                   {"connects", ts.connects},
                   {"connect_failures", ts.connect_failures},
                   {"rejected", rejected},
                   {"auth_failures", ts.auth_failures},
                   {"tls_failures", ts.tls_failures},
                   {"units", units},
                   {"time",
                    {{"source", timesync::to_string(cfg.time_source)},
                     {"epoch", station.epoch()},
                     {"replies", station.time_server().replies()},
                     {"unknown_unit", station.time_server().unknown()}}}};
  if (!ts.last_connect_error.empty()) j["last_connect_error"] = ts.last_connect_error;
  return j;
}

void run(const BaseOptions& o) {
  const base::BaseConfig cfg = load_config(o);
  // --view first: a bad address is a usage error before anything is connected.
  const auto viewer = ViewFeed::start(o.view, kCmd, o.json);
  auto est = plugin_host::Estimator::open(cfg.estimator.plugin, cfg.estimator.params_json);
  if (!est) {  // the plugin named by --plugin or the config: a usage/config error
    print_error(o.json, kCmd, est.error());
    exit_with(kExitUsage);
  }
  if (cfg.transport.kind != transport::TransportKind::mqtt) {
    print_error(
        o.json, kCmd, "invalid_argument",
        fmt::format(
            "{}: transport.kind: a base process needs mqtt (in_process is for `swarmloc sim`)",
            o.config));
    exit_with(kExitUsage);
  }
  // Swarm time is this clock (docs/runtime.md "Time"): the monotonic clock, or the realtime
  // clock a deployment disciplines with chrony or linuxptp. Receive stamps are taken on it too.
  const bool system_time = cfg.time_source == timesync::TimeSource::system;
  hal::Clock& clock = system_time ? static_cast<hal::Clock&>(hal::RealtimeClock::instance())
                                  : static_cast<hal::Clock&>(hal::SystemClock::instance());
  const transport::MqttConfig mc = mqtt_config(o, cfg, clock);
  const auto log = o.quiet ? runtime::null_sink() : runtime::stderr_sink();
  if (!mc.username.empty() && !mc.tls.enabled())
    log(runtime::LogLevel::warn, "mqtt",
        "transport.username without transport.ca_file: the password crosses the network in clear "
        "text");
  auto mq = transport::MqttTransport::create(mc);
  if (!mq) {
    print_error(o.json, kCmd, mq.error());
    exit_with(kExitNoDevice);
  }
  SystemTimeWatch system_watch(cfg.time_max_error_ms);
  if (system_time) system_watch.check(log, true);
  // --record: everything the base takes in and sends out, for `swarmloc replay`.
  std::shared_ptr<record::LogWriter> recorder;
  std::unique_ptr<record::RecordingTransport> recording;
  if (!o.record.empty()) {
    auto w = record::LogWriter::create(o.record);
    if (!w) {
      print_error(o.json, kCmd, w.error());
      exit_with(kExitUsage);
    }
    recorder = std::move(w).value();
    auto header = recorder->header({{"source", "base"},
                                    {"swarmloc_version", version()},
                                    {"config_file", std::filesystem::absolute(o.config).string()},
                                    {"t0_ns", record::to_ns(clock.now())},
                                    {"base", base::base_config_json(cfg)}});
    if (!header) {
      print_error(o.json, kCmd, header.error());
      exit_with(kExitUsage);
    }
    recording = std::make_unique<record::RecordingTransport>(**mq, clock, recorder);
  }
  transport::Transport& link = recording ? static_cast<transport::Transport&>(*recording) : **mq;
  base::BaseStation station(cfg, std::move(est).value(), link, clock, log);
  std::uint64_t record_failures_logged = 0;
  BrokerWatch watch(kCmd, mc, std::chrono::duration<double>(cfg.transport.connect_timeout_s));
  RejectionLog rejections;
  if (auto s = station.start(); !s) {
    print_error(o.json, kCmd, s.error());
    exit_with(kExitFailure);
  }
  const auto& stop_requested = stop_on_signals();
  const auto end = o.duration_s > 0 ? clock.now() + std::chrono::duration_cast<hal::Duration>(
                                                        std::chrono::duration<double>(o.duration_s))
                                    : hal::TimePoint::max();
  while (!stop_requested && clock.now() < end) {
    const auto next = std::min(station.step(), end);
    // Wait on the transport, not on a sleep: measurements are taken in as they arrive.
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(next - clock.now());
    link.poll(std::clamp(wait, std::chrono::milliseconds(0), std::chrono::milliseconds(100)));
    // The unit's rules (broker_watch.hpp): unreachable reasons logged, refused credentials and
    // no connection within transport.connect_timeout_s stop the base before its first connection.
    if (auto stop = watch.check(**mq, log)) {
      print_error(o.json, kCmd, stop->error);
      exit_with(stop->exit_code);
    }
    rejections.check((*mq)->stats(), station.stats(), log);
    if (system_time) system_watch.check(log);
    if (viewer && viewer->due()) {
      const auto ts = (*mq)->stats();
      view::SnapshotExtras ex;
      ex.source = "base";
      ex.now_s = timesync::seconds_of(clock.now());
      ex.transport = {{"connected", (*mq)->connected()},
                      {"connects", ts.connects},
                      {"inbox_dropped", ts.inbox_dropped},
                      {"rejected_invalid", ts.rejected - ts.spoofed},
                      {"rejected_spoofed", ts.spoofed}};
      viewer->publish(station, ex);
    }
    if (recorder && recorder->failures() > record_failures_logged) {
      if (record_failures_logged == 0)  // once: a full disk would say it for every record
        log(runtime::LogLevel::error, "record",
            recorder->last_error()->describe() + " (the base goes on; the log misses records)");
      record_failures_logged = recorder->failures();
    }
  }
  if (recorder) (void)recorder->write({{"type", "end"}, {"t_ns", record::to_ns(clock.now())}});
  link.poll(std::chrono::milliseconds(0));
  rejections.check((*mq)->stats(), station.stats(), log, true);
  const auto& st = station.stats();
  const auto ts = (*mq)->stats();
  nlohmann::json j = run_summary(cfg, station, ts, clock);
  if (recorder)
    j["record"] = {{"file", std::filesystem::absolute(o.record).string()},
                   {"records", recorder->records()},
                   {"failures", recorder->failures()}};
  // A run that never reached the broker heard nothing and published nothing: exit 3, as when
  // transport.connect_timeout_s ends the wait, not 0 with empty statistics.
  if (auto e = watch.never_connected(**mq)) {
    print_error(o.json, kCmd, hal::to_string(e->kind), e->describe(), j);
    exit_with(kExitNoDevice);
  }
  if (o.json)
    print_json(j, true);
  else
    fmt::print(
        "base: {} measurements accepted, {} duplicates dropped, {} estimator runs; rejected: {} "
        "invalid, {} spoofed, "
        "{} from unknown units\n",
        st.accepted, st.duplicates, st.solves, ts.rejected - ts.spoofed, ts.spoofed,
        st.unknown_unit);
}

}  // namespace

void register_base(CLI::App& root) {
  auto o = std::make_shared<BaseOptions>();
  auto* cmd = root.add_subcommand(
      kCmd, "Run the base station (estimator plugin, poses, LiDAR schedule) on MQTT");
  cmd->add_option("--config", o->config, "base.yaml")->required();
  cmd->add_option("--plugin", o->plugin, "Estimator plugin (overrides the config)");
  cmd->add_option("--params", o->params,
                  "Estimator params as a JSON object (overrides the config)");
  cmd->add_option("--duration", o->duration_s,
                  "Stop after this many seconds (default: until SIGINT/SIGTERM)")
      ->check(non_negative("s"));
  cmd->add_option("--record", o->record,
                  "Write the base station's log to FILE: every measurement taken in, every pose "
                  "and schedule sent (for `swarmloc replay`; docs/replay.md)");
  cmd->add_flag("--json", o->json, "Print the final statistics as JSON");
  cmd->add_flag("-q,--quiet", o->quiet, "No log on stderr");
  add_view_options(cmd, o->view);
  cmd->callback([o] { run(*o); });
}

}  // namespace swarmloc::app
