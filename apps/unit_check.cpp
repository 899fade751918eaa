#include "unit_check.hpp"

#include <fmt/format.h>

#include <chrono>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "output.hpp"
#include "swarmloc/hal/linux/kernel_clock.hpp"
#include "swarmloc/harness/bench.hpp"
#include "swarmloc/harness/sim_devices.hpp"
#include "swarmloc/lidar_lite_v3/registers.hpp"
#include "swarmloc/runtime/config.hpp"
#include "swarmloc/runtime/hardware.hpp"
#include "swarmloc/sim/scenario.hpp"
#include "swarmloc/transport/mqtt.hpp"

namespace swarmloc::app {

namespace {

using hal::ErrorKind;
using runtime::EndpointScheme;

struct Item {
  std::string name;
  bool ok = true;
  std::string detail, remedy;
  int code = kExitOk;  // the exit code this failure asks for
};

struct Checklist {
  std::vector<Item> items;
  void pass(std::string name, std::string detail) {
    items.push_back({std::move(name), true, std::move(detail), {}, kExitOk});
  }
  void fail(std::string name, int code, std::string detail, std::string remedy) {
    items.push_back({std::move(name), false, std::move(detail), std::move(remedy), code});
  }
  // A config mistake first (nothing else is worth fixing before it), then a device, then the rest.
  [[nodiscard]] int exit_code() const {
    int code = kExitOk;
    for (const auto& i : items) {
      if (i.ok) continue;
      if (i.code == kExitUsage) return kExitUsage;
      if (i.code == kExitNoDevice || code == kExitOk) code = i.code;
    }
    return code;
  }
};

// Everything the device checks look at: the config and the devices its endpoints chose.
struct Unit {
  Unit(const runtime::UnitConfig& c, runtime::Simulation m) : cfg(c), mode(m) {}
  const runtime::UnitConfig& cfg;
  runtime::Simulation mode = runtime::Simulation::none;
  hal::Clock* clock = &hal::SystemClock::instance();
  runtime::HardwareDevices::Opened hw;
  std::unique_ptr<harness::BenchDevices> bench;
  std::optional<sim::World> world;
  std::unique_ptr<harness::SimUnitDevices> world_devices;
  runtime::UnitDevices devices;
};

bool simulated(const runtime::Endpoint& e) {
  return e.scheme == EndpointScheme::sim;
}

// "the simulated XL430 (bench)" / "(world fig-3.1)": where a sim: device lives.
std::string sim_where(const Unit& u) {
  return u.mode == runtime::Simulation::world ? "world " + u.cfg.sim_scenario : u.bench->describe();
}

int code_for(const hal::Error& e) {
  return e.kind == ErrorKind::invalid_argument ? kExitUsage : kExitNoDevice;
}

// The scenario's world and its twins of this unit, as `swarmloc unit` simulates them; an
// unknown scenario or unit is a config mistake.
std::optional<hal::Error> open_world(Unit& u) {
  const std::vector<std::filesystem::path> dirs{
      "scenarios", std::filesystem::path(SWARMLOC_SOURCE_DIR) / "scenarios"};
  auto sc = sim::find_scenario(u.cfg.sim_scenario, dirs);
  if (!sc) return sc.error().with_context(u.cfg.source.string() + ": sim.scenario");
  auto world = sc->build_world(0);
  if (!world) return world.error();
  u.world.emplace(std::move(world).value());
  const sim::UnitSpec* spec = u.world->unit(u.cfg.unit);
  if (!spec)
    return hal::make_error(ErrorKind::invalid_argument,
                           fmt::format("{}: unit: '{}' is not a unit of scenario {}",
                                       u.cfg.source.string(), u.cfg.unit, sc->name));
  u.world_devices =
      std::make_unique<harness::SimUnitDevices>(*u.world, *spec, u.cfg.exposure_ms, u.cfg.sim_seed);
  u.clock = &u.world_devices->clock();
  u.devices = u.world_devices->attach(u.cfg);
  return std::nullopt;
}

// Opens what the endpoints name: the real devices one by one, the simulated ones on the bench
// or in the scenario's world.
std::optional<hal::Error> open_devices(Unit& u) {
  if (u.mode == runtime::Simulation::world) return open_world(u);
  u.hw = runtime::HardwareDevices::open_each(u.cfg, *u.clock);
  u.devices = u.hw.devices->devices();
  if (u.mode == runtime::Simulation::bench) {
    auto bench = harness::BenchDevices::create(u.cfg, *u.clock);
    if (!bench) return bench.error().with_context(u.cfg.source.string());
    u.bench = std::move(bench).value();
    const auto sim = u.bench->devices().attach(u.cfg);
    if (simulated(u.cfg.servo_endpoint)) u.devices.servo = sim.servo;
    if (simulated(u.cfg.lidar_endpoint)) u.devices.lidar = sim.lidar;
    if (simulated(u.cfg.camera_endpoint)) u.devices.camera = sim.camera;
  }
  return std::nullopt;
}

std::string config_detail(const runtime::UnitConfig& c, runtime::Simulation mode) {
  const char* how = mode == runtime::Simulation::none    ? "real devices"
                    : mode == runtime::Simulation::world ? "simulated in the scenario's world"
                                                         : "sim: devices alone on the bench";
  return fmt::format("{}: unit {} of swarm {}; servo {}, lidar {}, camera {} ({})",
                     c.source.string(), c.unit, c.swarm, c.servo_endpoint.str(),
                     c.lidar_endpoint.str(), c.camera_endpoint.str(), how);
}

// ---- servo --------------------------------------------------------------------------------

std::string servo_where(const Unit& u) {
  const auto& e = u.cfg.servo_endpoint;
  if (simulated(e))
    return fmt::format("servo ID {} at 1 Mbaud on the simulated bus ({})", u.cfg.servo_id,
                       sim_where(u));
  auto s = runtime::serial_settings(e, "servo.endpoint");
  return fmt::format("servo ID {} at {} baud on {}", u.cfg.servo_id, s ? s->baud : 57600, e.path);
}

std::string dxl_scan_hint(const Unit& u) {
  const auto& e = u.cfg.servo_endpoint;
  auto s = runtime::serial_settings(e, "servo.endpoint");
  return fmt::format(
      "`swarmloc dxl --port {} --baud {} scan` lists the IDs that answer (docs/"
      "bringup-dynamixel.md)",
      e.path, s ? s->baud : 57600);
}

std::string servo_open_remedy(const Unit& u, const hal::Error& e) {
  const std::string& path = u.cfg.servo_endpoint.path;
  switch (e.kind) {
    case ErrorKind::invalid_argument:
      return "fix servo.endpoint / servo.id as the message says (docs/runtime.md \"Real "
             "hardware\")";
    case ErrorKind::busy:
      return fmt::format("another process holds {} (a running `swarmloc unit`? `fuser {}`)", path,
                         path);
    case ErrorKind::not_found:
      return fmt::format(
          "plug the U2D2 in and check the path: `ls -l {}` (the udev rule makes "
          "/dev/swarmloc/dxl, docs/udev.md)",
          path);
    default:
      return fmt::format("check the permissions of {} (group dialout, docs/udev.md)", path);
  }
}

void check_servo(Checklist& c, Unit& u) {
  if (u.hw.servo) {
    c.fail("servo", code_for(*u.hw.servo), u.hw.servo->describe(),
           servo_open_remedy(u, *u.hw.servo));
    return;
  }
  auto p = u.devices.servo->probe();
  if (!p) {
    const bool wrong_model = p.error().kind == ErrorKind::unsupported;
    std::string remedy =
        wrong_model
            ? "servo.id names another servo: give the XL430's ID; "
            : "check the servo's supply (the U2D2 gives it no power), the cable, the baud rate "
              "(endpoint ?baud=) and servo.id; ";
    if (!simulated(u.cfg.servo_endpoint)) remedy += dxl_scan_hint(u);
    c.fail("servo", kExitNoDevice,
           wrong_model ? fmt::format("{}: {}", servo_where(u), p.error().message)
                       : fmt::format("no reply from {}: {}", servo_where(u), p.error().describe()),
           remedy);
    return;
  }
  const std::string what =
      fmt::format("{}: XL430-W250 (model {}, firmware {})", servo_where(u), p->model, p->firmware);
  if (p->alert())
    c.fail("servo", kExitNoDevice, what + ", hardware error alert set",
           fmt::format("read it with `swarmloc dxl --port {} get {} hardware_error_status`, fix "
                       "the cause (overload, heat, voltage), then `swarmloc dxl ... reboot {}`",
                       u.cfg.servo_endpoint.path, u.cfg.servo_id, u.cfg.servo_id));
  else
    c.pass("servo", what);
}

// ---- LiDAR --------------------------------------------------------------------------------

std::string lidar_where(const Unit& u) {
  const auto& e = u.cfg.lidar_endpoint;
  if (simulated(e)) return "the simulated LIDAR-Lite v3 (" + sim_where(u) + ")";
  return fmt::format("LIDAR-Lite v3 at 0x{:02x} on {}", lidar::reg::kDefaultAddress, e.str());
}

std::string lidar_remedy(const Unit& u, const hal::Error& e) {
  const auto& ep = u.cfg.lidar_endpoint;
  if (e.kind == ErrorKind::invalid_argument)
    return "fix lidar.endpoint / lidar.power_en as the message says (docs/runtime.md \"Real "
           "hardware\")";
  if (e.kind == ErrorKind::not_found && ep.scheme == EndpointScheme::i2c)
    return fmt::format("no {}: enable the I2C bus (Jetson: jetson-io) and check `ls /dev/i2c-*`",
                       ep.path);
  if (e.kind == ErrorKind::not_found) return "plug the MCP2221 in (or name its serial number)";
  if (e.kind == ErrorKind::busy) return "another process holds the bus or the POWER_EN line";
  const std::string bus = ep.scheme == EndpointScheme::i2c ? "--bus " + ep.path : "--mcp2221";
  return fmt::format(
      "check the LiDAR's 5 V (4.75-5.5 V), its SDA/SCL wires and the 680 uF "
      "capacitor across the supply (docs/bringup-lidar.md); `swarmloc lidar {} probe` talks to it "
      "alone",
      bus);
}

void check_lidar(Checklist& c, Unit& u) {
  if (u.hw.lidar) {
    c.fail("lidar", code_for(*u.hw.lidar), u.hw.lidar->describe(), lidar_remedy(u, *u.hw.lidar));
    return;
  }
  auto& l = *u.devices.lidar;
  auto probe = l.probe();  // STATUS, UNIT_ID_HIGH/LOW and the version registers
  if (!probe) {
    c.fail("lidar", kExitNoDevice,
           fmt::format("no answer from {}: {}", lidar_where(u), probe.error().describe()),
           lidar_remedy(u, probe.error()));
    return;
  }
  // initialize() is what the runtime's configure() does first (power, address, preset).
  auto m = [&l]() -> hal::Result<lidar::Measurement> {
    SWARMLOC_TRY(l.initialize());
    return l.measure(true);
  }();
  if (!m) {
    c.fail("lidar", kExitNoDevice,
           fmt::format("{} answers (serial 0x{:04x}) but no reading: {}", lidar_where(u),
                       probe->unit_id, m.error().describe()),
           lidar_remedy(u, m.error()));
    return;
  }
  const std::string what =
      fmt::format("{}: serial 0x{:04x}, status {}; one reading: {} cm", lidar_where(u),
                  probe->unit_id, probe->status.describe(), m->distance_cm);
  if (m->valid)
    c.pass("lidar", what);
  else if (m->reason == lidar::InvalidReason::weak_return ||
           m->reason == lidar::InvalidReason::invalid_signal)
    c.pass("lidar", fmt::format("{} (no return: nothing within 40 m in front of it?)", what));
  else
    c.fail("lidar", kExitNoDevice, fmt::format("{} ({})", what, lidar::to_string(m->reason)),
           "the LIDAR-Lite reports an internal fault: power-cycle it (lidar.power_en, or unplug "
           "it); if it stays, docs/bringup-lidar.md");
}

// ---- camera -------------------------------------------------------------------------------

std::string camera_where(const Unit& u) {
  const auto& e = u.cfg.camera_endpoint;
  return simulated(e) ? "the simulated camera (" + sim_where(u) + ")" : e.path;
}

std::string camera_remedy(const Unit& u, const hal::Error& e) {
  const auto& path = u.cfg.camera_endpoint.path;
  if (e.kind == ErrorKind::invalid_argument)
    return "fix camera.endpoint as the message says (docs/runtime.md \"Real hardware\")";
  if (e.kind == ErrorKind::busy)
    return fmt::format("another process streams from {} (`fuser {}`)", path, path);
  return fmt::format(
      "check the USB cable and `swarmloc camera list`; `swarmloc camera formats "
      "--device {}` shows the modes it has (docs/bringup-camera.md)",
      path);
}

void check_camera(Checklist& c, Unit& u) {
  if (u.hw.camera) {
    c.fail("camera", code_for(*u.hw.camera), u.hw.camera->describe(),
           camera_remedy(u, *u.hw.camera));
    return;
  }
  auto& cam = *u.devices.camera;
  const auto& cfg = u.cfg;
  if (auto s = cam.start({}); !s) {
    c.fail("camera", kExitNoDevice, camera_where(u) + ": " + s.error().describe(),
           camera_remedy(u, s.error()));
    return;
  }
  const auto t0 = u.clock->now();
  auto f = cam.next_frame(t0 + std::chrono::seconds(2));
  if (!f) {
    c.fail("camera", kExitNoDevice, camera_where(u) + ": no frame: " + f.error().describe(),
           camera_remedy(u, f.error()));
    cam.stop();
    return;
  }
  const double ms = std::chrono::duration<double, std::milli>(u.clock->now() - t0).count();
  const std::string what = fmt::format("{}: one {}x{} {} frame in {:.0f} ms", camera_where(u),
                                       f->width, f->height, hal::to_string(f->format), ms);
  const bool size_ok = f->width == cfg.camera_width && f->height == cfg.camera_height;
  cam.stop();
  if (size_ok)
    c.pass("camera", what);
  else
    c.fail("camera", kExitNoDevice,
           fmt::format("{}, not the {}x{} of camera.width/height (the nearest mode it has)", what,
                       cfg.camera_width, cfg.camera_height),
           simulated(cfg.camera_endpoint)
               ? fmt::format("the simulated camera is {}x{} ({}): set camera.width/height to it",
                             f->width, f->height, sim_where(u))
               : fmt::format("set camera.width/height to a UYVY/YUYV mode of `swarmloc camera "
                             "formats --device {}`",
                             cfg.camera_endpoint.path));
}

// ---- broker, schedule, time ---------------------------------------------------------------

// Connects with its own client id (a running unit's connection is not taken over) and waits
// for the first connection or the first failed attempt, at most 5 s.
void check_broker(Checklist& c, const runtime::UnitConfig& cfg) {
  if (cfg.transport.kind != transport::TransportKind::mqtt) {
    c.fail("broker", kExitUsage, "transport.kind: in_process is for `swarmloc sim`",
           "a unit process talks to the base station through a broker: transport: {kind: mqtt, "
           "host: ..., port: 1883}");
    return;
  }
  transport::MqttConfig mc;
  mc.client_id = "unit-" + cfg.unit + "-check";
  mc.swarm = cfg.swarm;
  if (auto s = cfg.transport.apply(cfg.source.parent_path(), cfg.source.string(), mc); !s) {
    c.fail("broker", kExitUsage, s.error().describe(),
           "fix the transport key it names (docs/security.md)");
    return;
  }
  const std::string broker = fmt::format("{}:{}", mc.host, mc.port);
  auto t = transport::MqttTransport::create(mc);
  if (!t) {
    c.fail("broker", kExitNoDevice, t.error().describe(), "see the message");
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const double limit_s =
      cfg.transport.connect_timeout_s > 0 ? std::min(5.0, cfg.transport.connect_timeout_s) : 5.0;
  while (!(*t)->connected() && (*t)->stats().connect_failures == 0 &&
         std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(limit_s))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const auto st = (*t)->stats();
  if ((*t)->connected()) {
    c.pass("broker", fmt::format("broker {} reached{}", broker,
                                 mc.username.empty() ? "" : " as user " + mc.username));
    return;
  }
  const bool refused = st.auth_failures > 0 || st.tls_failures > 0;
  c.fail("broker", kExitNoDevice,
         st.last_connect_error.empty()
             ? fmt::format("no connection to broker {} within {:.0f} s", broker, limit_s)
             : st.last_connect_error,
         refused ? "check transport.username/password_file or the TLS files against the "
                   "broker's (docs/security.md)"
                 : fmt::format("start the broker on {} (`systemctl status mosquitto`) or fix "
                               "transport.host/port; check the network between them",
                               broker));
}

void check_schedule(Checklist& c, const runtime::UnitConfig& cfg) {
  if (cfg.require_schedule)
    c.pass("schedule", fmt::format("lidar.require_schedule: true: the LiDAR fires at {} Hz only "
                                   "in the slots the base station publishes (`swarmloc base` "
                                   "must run)",
                                   cfg.lidar_rate_hz));
  else
    c.pass("schedule",
           fmt::format("lidar.require_schedule: false: the LiDAR fires at {} Hz whenever it "
                       "measures; two units ranging each other interfere (thesis §5.3.1)",
                       cfg.lidar_rate_hz));
}

void check_time(Checklist& c, const runtime::UnitConfig& cfg) {
  if (cfg.time.source == timesync::TimeSource::in_band) {
    c.pass("time", fmt::format("time.source: in_band: swarm time from the base station's "
                               "replies, one exchange every {} s once synced",
                               cfg.time.period_s));
    return;
  }
  auto k = hal::sys::read_kernel_clock_status();
  if (!k) {
    c.fail("time", kExitFailure, "adjtimex: " + k.error().describe(),
           "use time.source: in_band on this machine");
    return;
  }
  const std::string state =
      fmt::format("system clock {}synchronized, max error {:.1f} ms (time.max_error_ms {})",
                  k->synchronized ? "" : "NOT ", k->max_error_s * 1e3, cfg.time.max_error_ms);
  if (k->synchronized && k->max_error_s * 1e3 <= cfg.time.max_error_ms)
    c.pass("time", "time.source: system: " + state);
  else
    c.fail("time", kExitFailure, "time.source: system: " + state,
           "start chrony / systemd-timesyncd / linuxptp and wait until it is synchronized "
           "(`chronyc tracking`), or use time.source: in_band");
}

// ---- output -------------------------------------------------------------------------------

void print(const Checklist& c, const std::string& config, bool json) {
  const int code = c.exit_code();
  if (json) {
    nlohmann::json items = nlohmann::json::array();
    for (const auto& i : c.items)
      items.push_back({{"name", i.name},
                       {"ok", i.ok},
                       {"detail", i.detail},
                       {"remedy", i.ok ? nlohmann::json(nullptr) : nlohmann::json(i.remedy)}});
    print_json({{"config", config}, {"ok", code == kExitOk}, {"exit_code", code}, {"items", items}},
               true);
    return;
  }
  int failed = 0;
  for (const auto& i : c.items) {
    fmt::print("{:<4}  {:<8}  {}\n", i.ok ? "ok" : "FAIL", i.name, i.detail);
    if (!i.ok) fmt::print("{:14}-> {}\n", "", i.remedy);
    failed += i.ok ? 0 : 1;
  }
  if (failed == 0)
    fmt::print("all {} checks passed: `swarmloc unit --config {}` is ready to run\n",
               c.items.size(), config);
  else
    fmt::print("{} of {} checks failed (exit {})\n", failed, c.items.size(), code);
}

}  // namespace

int run_unit_check(const std::string& config_path, bool json) {
  Checklist c;
  auto cfg = runtime::load_unit_config(config_path);
  if (!cfg) {
    c.fail("config", kExitUsage, cfg.error().describe(),
           "fix the key it names; every key is described in docs/runtime.md");
    print(c, config_path, json);
    return c.exit_code();
  }
  auto mode = runtime::simulation_of(*cfg);
  if (!mode) {
    c.fail("config", kExitUsage, mode.error().describe(), "see the message");
    print(c, config_path, json);
    return c.exit_code();
  }
  Unit u(*cfg, *mode);
  if (auto e = open_devices(u)) {
    c.fail("config", code_for(*e), e->describe(), "fix the key it names");
    print(c, config_path, json);
    return c.exit_code();
  }
  c.pass("config", config_detail(*cfg, *mode));
  check_servo(c, u);
  check_lidar(c, u);
  check_camera(c, u);
  check_broker(c, *cfg);
  check_schedule(c, *cfg);
  check_time(c, *cfg);
  print(c, config_path, json);
  return c.exit_code();
}

}  // namespace swarmloc::app
