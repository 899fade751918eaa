// `swarmloc unit --config unit.yaml`: one sensor unit's runtime. The endpoints in the config
// choose the backends; with `sim:` endpoints the unit simulates its devices in the world of
// `sim.scenario`: its devices keep time on this process's monotonic clock, the world is seen
// at the realtime clock (the one clock separate processes, machines and time namespaces share),
// so several unit processes see one world and talk to a real base station through a real broker
// (the MQTT integration tests run three of these, each in its own time namespace). With serial:,
// i2c: / mcp2221: and v4l2: endpoints it runs the real XL430, LIDAR-Lite and camera
// (runtime::HardwareDevices, configs/unit-jetson.yaml).
#include <fmt/format.h>

#include <atomic>
#include <csignal>
#include <functional>
#include <memory>

#include "broker_watch.hpp"
#include "cli.hpp"
#include "signals.hpp"
#include "swarmloc/hal/mapped_clock.hpp"
#include "swarmloc/harness/bench.hpp"
#include "swarmloc/harness/harness.hpp"
#include "swarmloc/harness/sim_devices.hpp"
#include "swarmloc/runtime/config.hpp"
#include "swarmloc/runtime/hardware.hpp"
#include "swarmloc/runtime/unit_runtime.hpp"
#include "swarmloc/sim/scenario.hpp"
#include "swarmloc/transport/mqtt.hpp"
#include "unit_check.hpp"

namespace swarmloc::app {

namespace {

constexpr const char* kCmd = "unit";

struct UnitOptions {
  std::string config;
  double duration_s = 0;
  long long max_measurements = 0;
  bool json = false;
  bool quiet = false;
  bool check = false;
};

// The instant a `swarmloc unit` process looks at its simulated world: the realtime clock's
// seconds since the Unix epoch are world seconds, so every process on every machine agrees on
// where a robot is. The unit clock may run ahead of the monotonic clock by simulated device
// I/O (a bus transaction, a LiDAR acquisition); the world is seen that much later too.
hal::MappedClock shared_world_view(sim::World& world, const hal::ManualClock& unit) {
  const hal::TimePoint start = world.clock().now();
  return hal::MappedClock(unit, [start](hal::TimePoint local) {
    return start + hal::RealtimeClock::instance().now().time_since_epoch() +
           (local - hal::SystemClock::instance().now());
  });
}

std::vector<std::filesystem::path> scenario_dirs() {
  return {"scenarios", std::filesystem::path(SWARMLOC_SOURCE_DIR) / "scenarios"};
}

[[noreturn]] void fail(const UnitOptions& o, const hal::Error& e, int code) {
  print_error(o.json, kCmd, e);
  exit_with(code);
}

// The unit's MQTT client settings. Credentials and TLS files (docs/security.md): a missing or
// unreadable file stops the unit here, naming the key and the file.
transport::MqttConfig mqtt_config(const UnitOptions& o, const runtime::UnitConfig& cfg) {
  const std::string src = o.config;
  if (cfg.transport.kind != transport::TransportKind::mqtt)
    fail(o,
         hal::make_error(
             hal::ErrorKind::invalid_argument,
             fmt::format(
                 "{}: transport.kind: a unit process needs mqtt (in_process is for `swarmloc sim`)",
                 src)),
         kExitUsage);
  transport::MqttConfig mc;
  mc.client_id = "unit-" + cfg.unit;
  mc.swarm = cfg.swarm;
  if (auto s = cfg.transport.apply(cfg.source.parent_path(), src, mc); !s)
    fail(o, s.error(), kExitUsage);
  return mc;
}

// The end-of-run statistics (`--json`, and the error's details when delivery failed).
nlohmann::json run_summary(const runtime::UnitConfig& cfg, const runtime::UnitRuntime& rt,
                           const runtime::UnitDevices& devices, const transport::TransportStats& ts,
                           bool ever_connected, bool flushed) {
  const auto& st = rt.stats();
  const auto sync = rt.sync_report();
  const auto* source = rt.swarm_time();
  nlohmann::json time{{"source", timesync::to_string(cfg.time.source)},
                      {"state", timesync::to_string(rt.sync_state())},
                      {"offset_s", sync.offset_s},
                      {"sigma_ms", sync.sigma_s * 1e3},
                      {"rtt_ms", sync.rtt_s * 1e3},
                      {"drift_ppm", sync.drift_ppm},
                      {"sample_age_s", sync.age_s},
                      {"samples", sync.samples}};
  if (source) {
    const auto& c = source->counters();
    time["requests"] = c.requests;
    time["replies"] = c.replies;
    time["rejected"] = c.rejected;
    time["base_restarts"] = c.base_restarts;
  }
  nlohmann::json j{{"unit", cfg.unit},
                   {"epoch", rt.epoch()},
                   {"measurements", st.measurements},
                   {"measurements_unsynced", st.measurements_unsynced},
                   {"lidar_unsynced", st.lidar_unsynced},
                   {"lidar_not_scheduled", st.lidar_not_scheduled},
                   {"time_sync", time},
                   {"frames", st.frames},
                   {"lidar_readings", st.lidar_readings},
                   {"device_errors", st.device_errors},
                   {"recoveries", st.recoveries},
                   {"frame_timeouts", st.frame_timeouts},
                   {"camera_reopens", st.camera_reopens},
                   {"connected", ever_connected},
                   {"connects", ts.connects},
                   {"connect_failures", ts.connect_failures},
                   {"flushed", flushed},
                   {"unacknowledged", ts.outbox_size},
                   {"outbox_dropped", ts.outbox_dropped},
                   {"auth_failures", ts.auth_failures},
                   {"tls_failures", ts.tls_failures}};
  if (!ts.last_connect_error.empty()) j["last_connect_error"] = ts.last_connect_error;
  const auto cs = devices.camera->stats();
  j["camera"] = {{"frames", cs.frames},
                 {"dropped", cs.dropped},
                 {"corrupt", cs.corrupt},
                 {"skipped_stale", cs.skipped_stale},
                 {"stream_restarts", cs.stream_restarts},
                 {"timeout_reopens", cs.timeout_reopens}};
  return j;
}

// Transport, lifecycle and the step loop: the same for simulated and real devices. `advance`
// moves a simulated world's clock to the wall clock after every sleep (nothing for hardware).
void run_unit(const UnitOptions& o, const runtime::UnitConfig& cfg, runtime::UnitDevices devices,
              hal::Clock& clock, const std::function<void()>& advance) {
  const transport::MqttConfig mc = mqtt_config(o, cfg);
  const auto log = o.quiet ? runtime::null_sink() : runtime::stderr_sink();
  if (!mc.username.empty() && !mc.tls.enabled())
    log(runtime::LogLevel::warn, "mqtt",
        "transport.username without transport.ca_file: the password crosses the network in clear "
        "text");
  auto mq = transport::MqttTransport::create(mc);
  if (!mq) fail(o, mq.error(), kExitNoDevice);
  auto* mqtt = mq->get();
  std::unique_ptr<transport::Transport> transport = std::move(mq).value();
  BrokerWatch watch(kCmd, mc, std::chrono::duration<double>(cfg.transport.connect_timeout_s));

  runtime::UnitRuntime rt(cfg, devices, *transport, clock, log);
  if (auto s = rt.configure(); !s) fail(o, s.error(), kExitFailure);
  if (auto s = rt.activate(); !s) fail(o, s.error(), kExitFailure);
  const auto& stop_requested = stop_on_signals();
  auto& wall = hal::SystemClock::instance();
  const auto end = o.duration_s > 0 ? wall.now() + std::chrono::duration_cast<hal::Duration>(
                                                       std::chrono::duration<double>(o.duration_s))
                                    : hal::TimePoint::max();
  while (!stop_requested && wall.now() < end &&
         (o.max_measurements <= 0 ||
          rt.stats().measurements < static_cast<std::uint64_t>(o.max_measurements))) {
    auto next = rt.step();
    if (!next) fail(o, next.error(), kExitFailure);
    const auto wake = std::min({*next, end, wall.now() + std::chrono::milliseconds(50)});
    if (wake > wall.now()) wall.sleep_until(wake);
    advance();
    // Each failed connection attempt is logged with host, port and reason. Refused credentials
    // or a broker certificate that does not verify stop the unit before the first connection
    // (a misconfigured unit says so), and so does no connection within
    // transport.connect_timeout_s; after one it keeps retrying (an outage, a re-keyed broker).
    if (auto stop = watch.check(*mqtt, log)) fail(o, stop->error, stop->exit_code);
  }
  // Everything published is handed to the broker before the process goes; a unit that never
  // reached it has nothing to wait for (and an empty outbox is no proof of delivery).
  const bool ever_connected = transport->stats().connects > 0;
  const bool flushed = ever_connected && mqtt->flush(std::chrono::seconds(10));
  rt.stop();
  const auto& st = rt.stats();
  const auto* source = rt.swarm_time();
  const auto ts = transport->stats();
  const nlohmann::json j = run_summary(cfg, rt, devices, ts, ever_connected, flushed);
  // Not delivered is a failed run: never connected exits 3 (like a device that cannot be
  // opened), connected but messages left unacknowledged exits 1.
  std::optional<hal::Error> undelivered = watch.never_connected(*mqtt);
  if (!undelivered && !flushed)
    undelivered = hal::make_error(
        hal::ErrorKind::timeout,
        fmt::format("mqtt: {} message(s) not acknowledged by broker {} within 10 s after the run",
                    ts.outbox_size, watch.broker()));
  if (!o.json)
    fmt::print("unit {}: {} measurements published ({} frames), {}; {}\n", cfg.unit,
               st.measurements, st.frames,
               !ever_connected ? "never connected to the broker"
               : flushed       ? "outbox flushed"
                         : fmt::format("outbox NOT flushed ({} unacknowledged)", ts.outbox_size),
               source ? source->describe(clock.now()) : "no time source");
  if (undelivered) {
    print_error(o.json, kCmd, hal::to_string(undelivered->kind), undelivered->describe(), j);
    exit_with(ever_connected ? kExitFailure : kExitNoDevice);
  }
  if (o.json) print_json(j, true);
}

// Real devices: the endpoints' backends (termios, i2c-dev / MCP2221, libgpiod, V4L2), on the
// monotonic clock. A device that cannot be opened stops the unit naming key and device.
void run_hardware(const UnitOptions& o, const runtime::UnitConfig& cfg) {
  auto& clock = hal::SystemClock::instance();
  auto hw = runtime::HardwareDevices::open(cfg, clock);
  if (!hw) {
    const auto k = hw.error().kind;
    fail(o, hw.error(), k == hal::ErrorKind::invalid_argument ? kExitUsage : kExitNoDevice);
  }
  run_unit(o, cfg, (*hw)->devices(), clock, [] {});
}

// sim: endpoints without sim.scenario: each simulated device alone on the bench
// (harness/bench.hpp), the others real; all on the monotonic clock, as real devices keep it.
void run_bench(const UnitOptions& o, const runtime::UnitConfig& cfg) {
  auto& clock = hal::SystemClock::instance();
  auto hw = runtime::HardwareDevices::open(cfg, clock);
  if (!hw) {
    const auto k = hw.error().kind;
    fail(o, hw.error(), k == hal::ErrorKind::invalid_argument ? kExitUsage : kExitNoDevice);
  }
  auto bench = harness::BenchDevices::create(cfg, clock);
  if (!bench) fail(o, bench.error().with_context(o.config), kExitUsage);
  auto devices = (*hw)->devices();
  const auto sim = (*bench)->devices().attach(cfg);
  using runtime::EndpointScheme;
  if (cfg.servo_endpoint.scheme == EndpointScheme::sim) devices.servo = sim.servo;
  if (cfg.lidar_endpoint.scheme == EndpointScheme::sim) devices.lidar = sim.lidar;
  if (cfg.camera_endpoint.scheme == EndpointScheme::sim) devices.camera = sim.camera;
  run_unit(o, cfg, devices, clock, [] {});
}

void run_simulated(const UnitOptions& o, runtime::UnitConfig cfg) {
  const std::string src = o.config;
  auto bad = [&](const std::string& key, const std::string& why) {
    return hal::make_error(hal::ErrorKind::invalid_argument,
                           fmt::format("{}: {}: {}", src, key, why));
  };
  if (cfg.sim_scenario.empty())
    fail(o, bad("sim.scenario", "sim: endpoints need the scenario whose world to simulate"),
         kExitUsage);
  auto sc = sim::find_scenario(cfg.sim_scenario, scenario_dirs());
  if (!sc) fail(o, bad("sim.scenario", sc.error().message), kExitUsage);
  auto world = sc->build_world(0);
  if (!world) fail(o, world.error(), kExitFailure);
  const sim::UnitSpec* spec = world->unit(cfg.unit);
  if (!spec)
    fail(o, bad("unit", fmt::format("'{}' is not a unit of scenario {}", cfg.unit, sc->name)),
         kExitUsage);
  // Colours not given in the config are the world's landmark looks (what an operator would write).
  harness::UnitPlan plan{cfg.unit, {}, cfg.readings_per_target, cfg.require_schedule};
  for (const auto& t : cfg.targets) plan.targets.push_back(t.id);
  const auto from_world = harness::unit_config_for(*world, *spec, plan, {});
  for (std::size_t i = 0; i < cfg.targets.size(); ++i)
    if (!cfg.targets[i].colours_given) cfg.targets[i].colours = from_world.targets[i].colours;
  if (!cfg.lidar_model) cfg.lidar_model = from_world.lidar_model;

  // The devices run on this process's monotonic clock (its own, in a time namespace or on
  // another machine); the world is seen at the realtime clock, which every process shares.
  hal::ManualClock clock(hal::SystemClock::instance().now());
  hal::MappedClock view = shared_world_view(*world, clock);
  world->set_view_clock(&view);
  harness::SimUnitDevices devices(*world, *spec, cfg.exposure_ms, cfg.sim_seed, &clock);
  run_unit(o, cfg, devices.attach(cfg), clock,
           [&clock] { clock.advance_to(hal::SystemClock::instance().now()); });
  world->set_view_clock(nullptr);
}

void run(const UnitOptions& o) {
  if (o.check) {
    if (o.duration_s != 0 || o.max_measurements != 0)
      fail(o,
           hal::make_error(hal::ErrorKind::invalid_argument,
                           "--check opens and probes the devices once and never runs the unit: "
                           "drop --duration / --max-measurements"),
           kExitUsage);
    exit_with(run_unit_check(o.config, o.json));
  }
  auto cfg = runtime::load_unit_config(o.config);
  if (!cfg) fail(o, cfg.error(), kExitUsage);
  // All sim: with sim.scenario: that world; sim: without it: alone on the bench; none: real.
  auto mode = runtime::simulation_of(*cfg);
  if (!mode) fail(o, mode.error(), kExitUsage);
  if (*mode == runtime::Simulation::world)
    run_simulated(o, std::move(cfg).value());
  else if (*mode == runtime::Simulation::bench)
    run_bench(o, *cfg);
  else
    run_hardware(o, *cfg);
}

}  // namespace

void register_unit(CLI::App& root) {
  auto o = std::make_shared<UnitOptions>();
  auto* cmd = root.add_subcommand(
      kCmd, "Run one sensor unit's runtime (devices chosen by the config's endpoints)");
  cmd->add_option("--config", o->config, "unit.yaml")->required();
  cmd->add_option("--duration", o->duration_s,
                  "Stop after this many seconds (default: until SIGINT/SIGTERM)")
      ->check(non_negative("s"));
  cmd->add_option("--max-measurements", o->max_measurements,
                  "Stop after publishing this many measurements");
  cmd->add_flag("--json", o->json, "Print the final statistics as JSON");
  cmd->add_flag("-q,--quiet", o->quiet, "No lifecycle log on stderr");
  cmd->add_flag("--check", o->check,
                "Check the config and every device, broker and time source once, print a "
                "checklist (ok / FAIL and what to do), exit 0 only if all pass; never runs the "
                "unit");
  cmd->callback([o] { run(*o); });
}

}  // namespace swarmloc::app
