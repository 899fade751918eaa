// `swarmloc base --config base.yaml`: the base station (issue 7) on a real broker: collects
// measurements with sequence accounting, runs the configured estimator plugin at its rate,
// publishes poses and the LiDAR schedule.
#include <fmt/format.h>

#include <atomic>
#include <csignal>
#include <memory>

#include "cli.hpp"
#include "swarmloc/base/base_station.hpp"
#include "swarmloc/transport/mqtt.hpp"

namespace swarmloc::app {

namespace {

constexpr const char* kCmd = "base";
std::atomic<bool> g_stop{false};
void on_base_signal(int) { g_stop = true; }

struct BaseOptions {
  std::string config;
  std::optional<std::string> plugin, params;
  double duration_s = 0;
  bool json = false;
  bool quiet = false;
};

void run(const BaseOptions& o) {
  auto cfg = base::load_base_config(o.config);
  if (!cfg) {
    print_error(o.json, kCmd, cfg.error());
    exit_with(kExitUsage);
  }
  auto sel = estimator::override_selection(cfg->estimator, o.plugin, o.params);
  if (!sel) {
    print_error(o.json, kCmd, sel.error());
    exit_with(kExitUsage);
  }
  cfg->estimator = *sel;
  auto est = estimator::Estimator::open(sel->plugin, sel->params_json);
  if (!est) {
    print_error(o.json, kCmd, est.error());
    exit_with(kExitFailure);
  }
  if (cfg->transport_kind != "mqtt") {
    print_error(o.json, kCmd, "invalid_argument",
                fmt::format("{}: transport.kind: a base process needs mqtt (in_process is for `swarmloc sim`)", o.config));
    exit_with(kExitUsage);
  }
  transport::MqttConfig mc;
  mc.host = cfg->host;
  mc.port = cfg->port;
  mc.client_id = "base";
  mc.swarm = cfg->swarm;
  mc.inbox_capacity = 1 << 16;
  auto mq = transport::MqttTransport::create(mc);
  if (!mq) {
    print_error(o.json, kCmd, mq.error());
    exit_with(kExitNoDevice);
  }
  auto& clock = hal::SystemClock::instance();
  base::BaseStation station(*cfg, std::move(est).value(), **mq, clock,
                            o.quiet ? runtime::null_sink() : runtime::stderr_sink());
  if (auto s = station.start(); !s) {
    print_error(o.json, kCmd, s.error());
    exit_with(kExitFailure);
  }
  std::signal(SIGINT, on_base_signal);
  std::signal(SIGTERM, on_base_signal);
  const auto end = o.duration_s > 0 ? clock.now() + std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double>(o.duration_s))
                                    : hal::TimePoint::max();
  while (!g_stop && clock.now() < end) {
    const auto next = std::min(station.step(), end);
    // Wait on the transport, not on a sleep: measurements are taken in as they arrive.
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(next - clock.now());
    (*mq)->poll(std::clamp(wait, std::chrono::milliseconds(0), std::chrono::milliseconds(100)));
  }
  (*mq)->poll(std::chrono::milliseconds(0));
  nlohmann::json units = nlohmann::json::object();
  for (const auto& u : cfg->units) {
    const auto s = station.sequences().stats(u.id, transport::MessageKind::measurement);
    units[u.id] = {{"accepted", s.accepted}, {"duplicates", s.duplicates}, {"missing", s.missing},
                   {"late", s.late},         {"restarts", s.restarts},     {"epoch", s.epoch}};
  }
  const auto& st = station.stats();
  nlohmann::json j{{"received", st.received},       {"accepted", st.accepted}, {"duplicates", st.duplicates},
                   {"stale", st.stale},             {"unknown_unit", st.unknown_unit}, {"solves", st.solves},
                   {"poses_published", st.poses_published}, {"schedules_published", st.schedules_published},
                   {"connects", (*mq)->stats().connects}, {"units", units}};
  if (o.json)
    print_json(j, true);
  else
    fmt::print("base: {} measurements accepted, {} duplicates dropped, {} estimator runs\n", st.accepted, st.duplicates, st.solves);
}

}  // namespace

void register_base(CLI::App& root) {
  auto o = std::make_shared<BaseOptions>();
  auto* cmd = root.add_subcommand(kCmd, "Run the base station (estimator plugin, poses, LiDAR schedule) on MQTT");
  cmd->add_option("--config", o->config, "base.yaml")->required();
  cmd->add_option("--plugin", o->plugin, "Estimator plugin (overrides the config)");
  cmd->add_option("--params", o->params, "Estimator params as a JSON object (overrides the config)");
  cmd->add_option("--duration", o->duration_s, "Stop after this many seconds (default: until SIGINT/SIGTERM)");
  cmd->add_flag("--json", o->json, "Print the final statistics as JSON");
  cmd->add_flag("-q,--quiet", o->quiet, "No log on stderr");
  cmd->callback([o] { run(*o); });
}

}  // namespace swarmloc::app
