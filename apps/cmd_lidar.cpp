// `swarmloc lidar`: bring up a LIDAR-Lite v3 on a desk or on a unit — probe it, read it,
// configure it, re-address it, and turn a characterization recording into a model file
// (thesis §3.4.2.1). The same driver runs over i2c-dev, the MCP2221A through hidapi, and the
// register-level simulator on the mock bus.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "cli.hpp"
#include "swarmloc/hal/hex.hpp"
#include "swarmloc/hal/i2c_trace.hpp"
#include "swarmloc/hal/linux/gpio_line.hpp"
#include "swarmloc/hal/linux/i2c_dev.hpp"
#include "swarmloc/hal/linux/usb_enum.hpp"
#include "swarmloc/hal/mcp2221_i2c.hpp"
#include "swarmloc/hal/mock/mock_gpio.hpp"
#include "swarmloc/hal/mock/mock_i2c.hpp"
#include "swarmloc/lidar_lite_v3/lidar_lite_v3.hpp"
#include "swarmloc/lidar_lite_v3/sim/lidar_lite_v3_sim.hpp"
#include "swarmloc/sensing/lidar_characterization.hpp"
#include "swarmloc/sensing/sensor_characterization.hpp"
#include "unit_devices.hpp"

namespace swarmloc::app {

namespace {

using hal::hex_byte;
using nlohmann::json;
constexpr const char* kCmd = "lidar";
// `lidar scan` range: 0x00-0x07 and 0x78-0x7f are reserved by the I2C specification.
constexpr int kScanFirst = 0x08;
constexpr int kScanLast = 0x77;
constexpr hal::Duration kScanTimeout = std::chrono::milliseconds(25);

struct Options {
  std::string config;
  std::string bus;
  std::optional<std::string> mcp2221;  // serial, possibly empty
  bool sim = false;
  std::string address = "0x62";
  std::string power_gpio;
  bool power_active_low = false;  // lidar.power_en.active_low of --config
  std::string preset = "balanced";
  bool json = false;
  bool trace = false;
  // sim
  double sim_range_mm = 2000.0;
  std::string sim_unit = "S1";
  std::string sim_fault;
  double sim_weak = 0.0;
  // read
  long long count = 10;
  double rate_hz = 0;
  bool no_bias_correction = false;
  std::string record;
  double truth_mm = 0;
  // preset / set-address
  std::string preset_name;
  std::string new_address;
  bool keep_default = false;
  // characterize
  std::string csv;
  std::string out;
  std::string plot;
  std::string unit;
  // scan
  std::string probe = "auto";
};

[[noreturn]] void fail(const Options& o, const hal::Error& e, int code = kExitFailure) {
  print_error(o.json, kCmd, e);
  exit_with(code);
}

// Everything a device command needs, kept alive together.
struct Session {
  hal::Clock* clock = &hal::SystemClock::instance();
  std::unique_ptr<hal::I2cBus> owned_bus;
  std::unique_ptr<hal::GpioLine> owned_power;
  // simulator pieces
  std::unique_ptr<hal::mock::MockI2cBus> sim_bus;
  std::unique_ptr<hal::mock::MockGpioLine> sim_power;
  std::unique_ptr<lidar::sim::LidarLiteV3Sim> sim;
  std::unique_ptr<hal::TracingI2cBus> trace_bus;  // --trace: wraps the bus chosen above
  hal::I2cBus* bus = nullptr;
  hal::GpioLine* power = nullptr;
  std::unique_ptr<lidar::LidarLiteV3> dev;
};

// --config: the options not given on the command line from the unit's lidar: section. A
// backend given here (--bus, --mcp2221, --sim) replaces lidar.endpoint as a whole.
void apply_unit_config(const CLI::App& app, Options& o) {
  if (o.config.empty()) return;
  const auto cfg = load_unit_or_exit(kCmd, o.config, o.json);
  auto s = lidar_settings(cfg);
  if (!s) fail(o, s.error(), kExitUsage);
  if (!given(app, "--bus") && !given(app, "--mcp2221") && !given(app, "--sim")) {
    o.bus = s->bus;
    o.mcp2221 = s->mcp2221;
    o.sim = s->sim;
  }
  if (!given(app, "--address")) o.address = hex_byte(s->address);
  if (!given(app, "--power-gpio") && s->power_en) {
    o.power_gpio = fmt::format("{}:{}", s->power_en->chip, s->power_en->line);
    o.power_active_low = s->power_en->active_low;
  }
}

lidar::sim::Fault parse_fault(const Options& o) {
  const auto eq = o.sim_fault.find('=');
  const std::string kind = o.sim_fault.substr(0, eq);
  long long n = 0;
  if (kind != "stuck-busy") {
    if (eq == std::string::npos)
      throw CLI::ValidationError("--sim-fault",
                                 "'" + o.sim_fault + "' needs =N (hang-after=N, nack-every=N)");
    n = parse_integer(o.sim_fault.substr(eq + 1), kind == "nack-every" ? 1 : 0, 1'000'000'000,
                      "--sim-fault");
  }
  if (kind == "hang-after")
    return {lidar::sim::FaultKind::hang_after, static_cast<std::uint64_t>(n)};
  if (kind == "nack-every")
    return {lidar::sim::FaultKind::nack_every, static_cast<std::uint64_t>(n)};
  if (kind == "stuck-busy") return {lidar::sim::FaultKind::stuck_busy, 0};
  throw CLI::ValidationError(
      "--sim-fault", "unknown fault '" + kind + "' (hang-after=N, nack-every=N, stuck-busy)");
}

void open_session(const Options& o, Session& s) {
  const int backends = (o.bus.empty() ? 0 : 1) + (o.mcp2221 ? 1 : 0) + (o.sim ? 1 : 0);
  if (backends != 1)
    throw CLI::ValidationError("lidar",
                               "choose exactly one of --bus /dev/i2c-N, --mcp2221 [SERIAL], --sim "
                               "(or --config unit.yaml for its lidar.endpoint)");
  lidar::LidarConfig cfg;
  cfg.address = static_cast<std::uint8_t>(parse_integer(o.address, 0x08, 0x77, "--address"));
  auto preset = lidar::parse_preset(o.preset);
  if (!preset) throw CLI::ValidationError("--preset", preset.error().message);
  cfg.preset = *preset;
  if (auto v = lidar::validate(cfg); !v) throw CLI::ValidationError("--address", v.error().message);

  if (o.sim) {
    s.sim_bus = std::make_unique<hal::mock::MockI2cBus>(*s.clock, "sim");
    s.sim_bus->set_bus_speed_hz(400'000);  // wire time as on a 400 kHz bus
    s.sim_bus->set_logging(false);
    s.sim_power = std::make_unique<hal::mock::MockGpioLine>(*s.clock, "sim POWER_EN");
    s.sim = std::make_unique<lidar::sim::LidarLiteV3Sim>(
        *s.clock, o.sim_unit == "S2" ? 0x5a22 : 0x5a11,
        static_cast<std::uint64_t>(s.clock->now().time_since_epoch().count()));
    // The same unit definition the world simulator uses (configs/sensors/thesis-S*.yaml).
    auto unit = sensing::thesis_characterization(o.sim_unit);
    if (!unit) throw CLI::ValidationError("--sim-unit", unit.error().message);
    s.sim->set_unit_model({unit->lidar.k, unit->lidar.b, unit->lidar.sigma_cm});
    s.sim->set_true_range_mm(o.sim_range_mm);
    s.sim->set_weak_return_probability(o.sim_weak);
    if (!o.sim_fault.empty()) s.sim->inject(parse_fault(o));
    s.sim->follow_power_line(*s.sim_power);
    s.sim_bus->attach(*s.sim);
    s.bus = s.sim_bus.get();
    s.power = s.sim_power.get();
  } else if (!o.bus.empty()) {
    auto b = hal::sys::open_i2c_dev(o.bus);
    if (!b) fail(o, b.error(), kExitNoDevice);
    s.owned_bus = std::move(*b);
    s.bus = s.owned_bus.get();
  } else {
    auto hid = hal::sys::make_hidapi_enumerator();
    if (!hid) fail(o, hid.error(), kExitNoDevice);
    auto b = hal::open_mcp2221(**hid, *s.clock, *o.mcp2221);
    if (!b) fail(o, b.error(), kExitNoDevice);
    // The LIDAR-Lite supports 400 kHz (Garmin library's fast I2C).
    if (auto sp = (*b)->set_speed_hz(400'000); !sp) fail(o, sp.error(), kExitNoDevice);
    s.owned_bus = std::move(*b);
    s.bus = s.owned_bus.get();
  }
  if (!o.power_gpio.empty() && !o.sim) {
    const auto colon = o.power_gpio.rfind(':');
    if (colon == std::string::npos || colon == 0)
      throw CLI::ValidationError("--power-gpio",
                                 "'" + o.power_gpio + "' is not CHIP:LINE (e.g. gpiochip0:17)");
    const auto line = static_cast<unsigned>(
        parse_integer(o.power_gpio.substr(colon + 1), 0, 1023, "--power-gpio"));
    // Requested driving the unit on: the line never drops to its pull on the way.
    auto g = hal::sys::open_gpio_line(o.power_gpio.substr(0, colon), line, "swarmloc-lidar",
                                      o.power_active_low, hal::sys::GpioStart::active);
    if (!g) fail(o, g.error(), kExitNoDevice);
    s.owned_power = std::move(*g);
    s.power = s.owned_power.get();
  }
  if (o.trace) {
    static const hal::TimePoint origin = s.clock->now();
    s.trace_bus = std::make_unique<hal::TracingI2cBus>(*s.bus, *s.clock,
                                                       hal::print_i2c_trace(std::cerr, origin));
    s.bus = s.trace_bus.get();
  }
  s.dev = std::make_unique<lidar::LidarLiteV3>(*s.bus, *s.clock, cfg, s.power);
  s.dev->set_recovery_listener([json_out = o.json](const lidar::RecoveryEvent& e) {
    // Logged on stderr so --json stdout stays one object per line.
    std::cerr << fmt::format("swarmloc lidar: recovery by {} after \"{}\": {}{}\n",
                             to_string(e.kind), e.cause,
                             e.succeeded ? "unit back" : "FAILED: ", e.detail);
    (void)json_out;
  });
}

json status_json(const lidar::DeviceStatus& st) {
  return {{"raw", st.raw},
          {"busy", st.busy()},
          {"healthy", st.healthy()},
          {"invalid_signal", st.invalid_signal()},
          {"signal_overflow", st.signal_overflow()},
          {"reference_overflow", st.reference_overflow()},
          {"secondary_return", st.secondary_return()},
          {"process_error", st.process_error()}};
}

void do_probe(const Options& o, bool info) {
  Session s;
  open_session(o, s);
  if (s.power) {
    // Power the unit (already requested active; a released POWER_EN would also power it, through
    // its pull-up).
    if (auto p = s.power->set_active(true); !p) fail(o, p.error(), kExitNoDevice);
    s.clock->sleep_for(s.dev->config().startup_time);
  }
  auto p = s.dev->probe();
  if (!p) fail(o, p.error(), kExitNoDevice);
  json j{{"bus", s.bus->describe()},
         {"address", hex_byte(p->address)},
         {"unit_id", fmt::format("0x{:04x}", p->unit_id)},
         {"status", status_json(p->status)},
         {"hardware_version", p->hardware_version},
         {"software_version", p->software_version}};
  if (info) {
    json regs;
    for (auto [name, r] : {std::pair{"SIG_COUNT_VAL", lidar::reg::kSigCountVal},
                           std::pair{"ACQ_CONFIG_REG", lidar::reg::kAcqConfigReg},
                           std::pair{"THRESHOLD_BYPASS", lidar::reg::kThresholdBypass},
                           std::pair{"OUTER_LOOP_COUNT", lidar::reg::kOuterLoopCount},
                           std::pair{"REF_COUNT_VAL", lidar::reg::kRefCountVal},
                           std::pair{"MEASURE_DELAY", lidar::reg::kMeasureDelay},
                           std::pair{"I2C_CONFIG", lidar::reg::kI2cConfig},
                           std::pair{"POWER_CONTROL", lidar::reg::kPowerControl}}) {
      auto v = s.dev->read_register(r);
      if (!v) fail(o, v.error());
      regs[name] = hex_byte(*v);
    }
    j["registers"] = regs;
    std::string matches = "custom";
    for (auto preset : lidar::all_presets()) {
      const auto pr = lidar::preset_registers(preset);
      if (regs["SIG_COUNT_VAL"] == hex_byte(pr.sig_count_val) &&
          regs["ACQ_CONFIG_REG"] == hex_byte(pr.acq_config) &&
          regs["THRESHOLD_BYPASS"] == hex_byte(pr.threshold_bypass))
        matches = std::string(to_string(preset));
    }
    j["preset"] = matches;
    if (s.sim)
      j["sim_acquisition_ms"] =
          std::chrono::duration<double, std::milli>(s.sim->acquisition_time(false)).count();
  }
  if (o.json) {
    print_json(j, true);
    return;
  }
  std::cout << fmt::format("LIDAR-Lite v3 at {} on {}\n  serial {}  hw {}  sw {}\n  status: {}\n",
                           hex_byte(p->address), s.bus->describe(), j["unit_id"].get<std::string>(),
                           p->hardware_version, p->software_version, p->status.describe());
  if (info) {
    std::cout << "  preset: " << j["preset"].get<std::string>() << "\n";
    for (auto& [k, v] : j["registers"].items())
      std::cout << fmt::format("  {:<17} {}\n", k, v.get<std::string>());
  }
}

void do_read(const Options& o) {
  // One reading per line as it is taken, also into a pipe (`lidar read | tee`) or a file: a
  // stdout that is not a terminal is otherwise block-buffered (before any output: C11 7.21.5.6).
  std::setvbuf(stdout, nullptr, _IOLBF, BUFSIZ);
  Session s;
  open_session(o, s);
  if (auto st = s.dev->initialize(); !st) fail(o, st.error(), kExitNoDevice);
  std::ofstream rec;
  if (!o.record.empty()) {
    if (!(o.truth_mm > 0))
      throw CLI::ValidationError("--truth-mm",
                                 "--record needs the true distance --truth-mm MM (> 0)");
    const bool fresh =
        !std::filesystem::exists(o.record) || std::filesystem::file_size(o.record) == 0;
    rec.open(o.record, std::ios::app);
    if (!rec) fail(o, hal::errno_error("cannot open '" + o.record + "'", errno), kExitUsage);
    if (fresh) rec << "true_mm,reading_cm,valid\n";
  }
  const hal::TimePoint start = s.clock->now();
  const hal::Duration period = o.rate_hz > 0
                                   ? hal::Duration{static_cast<hal::Duration::rep>(1e9 / o.rate_hz)}
                                   : hal::Duration::zero();
  hal::TimePoint next = start;
  std::uint64_t got = 0, invalid = 0, errors = 0;
  hal::TimePoint last = start;
  for (long long i = 0; i < o.count; ++i) {
    if (period > hal::Duration::zero()) {
      s.clock->sleep_until(next);
      next += period;
    }
    auto m = o.no_bias_correction ? s.dev->measure(false) : s.dev->measure();
    const double t = std::chrono::duration<double>(s.clock->now() - start).count();
    if (!m) {
      ++errors;
      if (o.json)
        std::cout << json_text(json{{"t", t},
                                    {"error", hal::to_string(m.error().kind)},
                                    {"message", m.error().describe()}})
                  << "\n";
      else
        std::cerr << fmt::format("swarmloc lidar: {:.4f} s: {}\n", t, m.error().describe());
      continue;
    }
    ++got;
    last = m->time;
    if (!m->valid) ++invalid;
    if (rec.is_open())
      rec << fmt::format("{},{},{}\n", o.truth_mm, m->distance_cm, m->valid ? 1 : 0);
    const double tm = std::chrono::duration<double>(m->time - start).count();
    if (o.json) {
      json j{{"t", tm},
             {"distance_cm", m->distance_cm},
             {"valid", m->valid},
             {"signal_strength", m->signal_strength},
             {"bias_corrected", m->bias_corrected}};
      if (!m->valid) j["reason"] = to_string(m->reason);
      std::cout << json_text(j) << "\n";
    } else {
      std::cout << fmt::format("{:9.4f} s  {:5} cm  {:<20} strength {:3}{}\n", tm, m->distance_cm,
                               m->valid ? "valid" : std::string(to_string(m->reason)),
                               m->signal_strength, m->bias_corrected ? "  (bias corrected)" : "");
    }
  }
  const double elapsed = std::chrono::duration<double>(last - start).count();
  const double rate = elapsed > 0 ? static_cast<double>(got) / elapsed : 0.0;
  const auto st = s.dev->stats();
  if (o.json) {
    std::cout << json_text(json{{"count", got},
                                {"rate_hz", rate},
                                {"invalid", invalid},
                                {"errors", errors},
                                {"recoveries", st.recoveries}})
              << std::endl;
  } else {
    std::cout << fmt::format(
        "{} readings in {:.3f} s ({:.1f} Hz), {} invalid, {} errors, {} recoveries\n", got, elapsed,
        rate, invalid, errors, st.recoveries);
  }
  if (got == 0) exit_with(kExitFailure);
}

void do_preset(const Options& o) {
  auto p = lidar::parse_preset(o.preset_name);
  if (!p) throw CLI::ValidationError("NAME", p.error().message);
  Session s;
  open_session(o, s);
  if (auto st = s.dev->apply_preset(*p); !st) fail(o, st.error());
  const auto r = lidar::preset_registers(*p);
  if (o.json) {
    print_json({{"preset", to_string(*p)},
                {"SIG_COUNT_VAL", hex_byte(r.sig_count_val)},
                {"ACQ_CONFIG_REG", hex_byte(r.acq_config)},
                {"THRESHOLD_BYPASS", hex_byte(r.threshold_bypass)}},
               true);
  } else {
    std::cout << fmt::format(
        "preset {}: SIG_COUNT_VAL={} ACQ_CONFIG_REG={} THRESHOLD_BYPASS={} (lost on power cycle)\n",
        to_string(*p), hex_byte(r.sig_count_val), hex_byte(r.acq_config),
        hex_byte(r.threshold_bypass));
  }
}

void do_set_address(const Options& o) {
  const auto addr = static_cast<std::uint8_t>(parse_integer(o.new_address, 0x08, 0x77, "ADDR"));
  Session s;
  open_session(o, s);
  if (auto st = s.dev->change_address(addr, !o.keep_default); !st) fail(o, st.error());
  if (o.json) {
    print_json({{"address", hex_byte(addr)},
                {"default_address_disabled", !o.keep_default},
                {"volatile", true}},
               true);
  } else {
    std::cout << fmt::format(
        "unit now answers at {}{}; the change is lost on power cycle or reset\n", hex_byte(addr),
        o.keep_default ? " and 0x62" : " only");
  }
}

void do_characterize(const Options& o) {
  auto samples = sensing::read_characterization_csv(std::filesystem::path(o.csv));
  if (!samples) fail(o, samples.error());
  sensing::CharacterizeOptions co;
  co.unit = o.unit;
  auto c = sensing::characterize(*samples, co);
  // Data that cannot be a LIDAR-Lite recording (a column in the wrong unit) are rejected input.
  if (!c)
    fail(o, c.error(),
         c.error().kind == hal::ErrorKind::invalid_argument ? kExitUsage : kExitFailure);
  if (!o.out.empty())
    if (auto st = sensing::save_lidar_model(c->model, o.out); !st) fail(o, st.error());
  std::string plot = o.plot;
  if (plot.empty() && !o.out.empty())
    plot = std::filesystem::path(o.out).replace_extension(".svg").string();
  if (!plot.empty())
    if (auto st = sensing::write_characterization_plot(*c, plot); !st) fail(o, st.error());
  if (o.json) {
    json d = json::array();
    for (const auto& x : c->distances)
      d.push_back({{"true_mm", x.true_mm},
                   {"n", x.n},
                   {"invalid", x.invalid},
                   {"mean_cm", x.mean_cm},
                   {"sd_cm", x.sd_cm},
                   {"residual_cm", x.residual_cm}});
    print_json({{"unit", c->model.unit},
                {"k", c->model.k},
                {"b", c->model.b},
                {"samples", c->samples},
                {"invalid", c->invalid},
                {"rms_residual_cm", c->rms_residual_cm},
                {"distances", d},
                {"model_file", o.out.empty() ? json(nullptr) : json(o.out)},
                {"plot_file", plot.empty() ? json(nullptr) : json(plot)}},
               true);
    return;
  }
  std::cout << fmt::format(
      "d_M[cm] = {:.5f} * d[mm] {} {:.4f}   ({} readings, {} invalid, rms residual {:.2f} cm)\n",
      c->model.k, c->model.b < 0 ? '-' : '+', std::abs(c->model.b), c->samples, c->invalid,
      c->rms_residual_cm);
  std::cout << "  true mm      n  invalid   mean cm   sigma cm  residual cm\n";
  for (const auto& x : c->distances)
    std::cout << fmt::format("  {:8.1f} {:6} {:8} {:9.2f} {:10.2f} {:12.2f}\n", x.true_mm, x.n,
                             x.invalid, x.mean_cm, x.sd_cm, x.residual_cm);
  if (!o.out.empty()) std::cout << "model written to " << o.out << "\n";
  if (!plot.empty()) std::cout << "plot written to " << plot << "\n";
}

// How `lidar scan` probes one address. As i2c-tools' i2cdetect in its default mode: a quick
// write (START, address+W, STOP: no data byte, so nothing can be written; a LIDAR-Lite v3
// needs a register and a value in one burst to change anything) everywhere except 0x30-0x37
// and 0x50-0x5f, where EEPROMs live that a quick write can corrupt (AT24RF08) or
// write-protect: there a one-byte read, which only returns the byte at the device's pointer.
enum class ProbeKind { quick_write, read_byte };

ProbeKind probe_for(std::string_view mode, std::uint8_t addr) {
  if (mode == "quick") return ProbeKind::quick_write;
  if (mode == "read") return ProbeKind::read_byte;
  const bool eeprom_range = (addr >= 0x30 && addr <= 0x37) || (addr >= 0x50 && addr <= 0x5f);
  return eeprom_range ? ProbeKind::read_byte : ProbeKind::quick_write;
}

std::string scan_note(const Options& o, std::uint8_t addr) {
  if (addr == lidar::reg::kDefaultAddress) return "LIDAR-Lite v3 default address";
  if (addr == parse_integer(o.address, 0x08, 0x77, "--address")) return "--address";
  return "";
}

// The i2cdetect table: "--" no answer, the address in hex where a device acknowledged.
void print_scan_grid(const std::vector<std::uint8_t>& found) {
  std::cout << "     0  1  2  3  4  5  6  7  8  9  a  b  c  d  e  f\n";
  for (int row = 0; row < 0x80; row += 0x10) {
    std::cout << fmt::format("{:02x}:", row);
    for (int a = row; a < row + 0x10 && a <= kScanLast; ++a) {
      if (a < kScanFirst)
        std::cout << "   ";
      else if (std::find(found.begin(), found.end(), a) != found.end())
        std::cout << " " << hal::hex_digits(static_cast<std::uint8_t>(a));
      else
        std::cout << " --";
    }
    std::cout << "\n";
  }
}

void do_scan(const Options& o) {
  if (o.probe != "auto" && o.probe != "quick" && o.probe != "read")
    throw CLI::ValidationError("--probe", "'" + o.probe + "' is not auto, quick or read");
  Session s;
  open_session(o, s);
  if (s.power) {
    if (auto p = s.power->set_active(true); !p) fail(o, p.error(), kExitNoDevice);
    s.clock->sleep_for(s.dev->config().startup_time);
  }
  std::vector<std::uint8_t> found;
  json list = json::array();
  std::optional<hal::Error> other;  // the first failure that was not a NACK
  int failures = 0;
  bool quick_unsupported = false;
  for (int a = kScanFirst; a <= kScanLast; ++a) {
    const auto addr = static_cast<std::uint8_t>(a);
    auto kind = probe_for(o.probe, addr);
    if (kind == ProbeKind::quick_write && quick_unsupported) kind = ProbeKind::read_byte;
    std::array<std::uint8_t, 1> byte{};
    auto read =
        kind == ProbeKind::read_byte ? std::span<std::uint8_t>(byte) : std::span<std::uint8_t>();
    auto st = s.bus->transfer(addr, {}, read, kScanTimeout, hal::I2cFraming::stop_between);
    if (!st && st.error().kind == hal::ErrorKind::unsupported && kind == ProbeKind::quick_write &&
        o.probe == "auto") {
      // Some adapters cannot send an address alone; i2cdetect then reads a byte as well.
      quick_unsupported = true;
      kind = ProbeKind::read_byte;
      st = s.bus->transfer(addr, {}, byte, kScanTimeout, hal::I2cFraming::stop_between);
    }
    if (st) {
      found.push_back(addr);
      const std::string note = scan_note(o, addr);
      list.push_back({{"address", hex_byte(addr)},
                      {"probe", kind == ProbeKind::read_byte ? "read_byte" : "quick_write"},
                      {"note", note.empty() ? json(nullptr) : json(note)}});
    } else if (st.error().kind != hal::ErrorKind::nack) {
      ++failures;
      if (!other) other = st.error();
    }
  }
  if (found.empty() && failures == kScanLast - kScanFirst + 1)
    fail(o, other->with_context("no address could be probed"), kExitNoDevice);
  if (o.json) {
    print_json({{"bus", s.bus->describe()}, {"probe", o.probe}, {"found", list}}, true);
  } else {
    print_scan_grid(found);
    for (const auto& j : list)
      if (!j["note"].is_null())
        std::cout << j["address"].get<std::string>() << "  " << j["note"].get<std::string>()
                  << "\n";
    const char* how = o.probe == "read"    ? "read-byte probes"
                      : o.probe == "quick" ? "quick-write probes"
                      : quick_unsupported  ? "read-byte probes (the adapter cannot quick-write)"
                                           : "quick writes (read byte at 0x30-0x37, 0x50-0x5f)";
    std::cout << fmt::format("{} of {} addresses acknowledged on {}; {}\n", found.size(),
                             kScanLast - kScanFirst + 1, s.bus->describe(), how);
  }
  if (other && !o.json)
    std::cerr << "swarmloc lidar: warning: " << failures << " probe(s) failed other than by a "
              << "NACK, e.g. " << other->describe() << "\n";
  if (found.empty()) exit_with(kExitNotFound);
}

}  // namespace

void register_lidar(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "lidar", "Garmin LIDAR-Lite v3: probe, read, configure, re-address, characterize");
  auto o = std::make_shared<Options>();
  cmd->require_subcommand(1);
  cmd->add_option("--config", o->config,
                  "unit.yaml: the backend, --address and --power-gpio from its lidar: section "
                  "(options given here win)")
      ->check(CLI::ExistingFile);
  cmd->add_option(
      "--bus", o->bus,
      "Linux i2c-dev node, e.g. /dev/i2c-1" + config_default("lidar.endpoint i2c:PATH"));
  cmd->add_option("--mcp2221", o->mcp2221,
                  "MCP2221A USB-I2C bridge through hidapi (optional serial)" +
                      config_default("lidar.endpoint mcp2221:[SERIAL]"))
      ->expected(0, 1);
  cmd->add_flag(
      "--sim", o->sim,
      "Register-level simulated LIDAR-Lite on a mock bus" + config_default("lidar.endpoint sim:"));
  cmd->add_option(
      "--address", o->address,
      "7-bit address of the unit (default 0x62" + config_default("lidar.address") + ")");
  cmd->add_option("--power-gpio", o->power_gpio,
                  "POWER_EN line as CHIP:LINE (e.g. gpiochip0:17) for recovery" +
                      config_default("lidar.power_en"));
  // Runs once the command line is parsed (after --help), before the subcommand's callback.
  cmd->parse_complete_callback([cmd, o] { apply_unit_config(*cmd, *o); });
  cmd->add_option("--preset", o->preset, "Configuration applied when reading (default balanced)");
  cmd->add_flag("--json", o->json, "JSON output (one object per line for read)");
  cmd->add_flag("--trace", o->trace,
                "print every I2C transfer on stderr: address, bytes written and read, result");
  cmd->add_option("--sim-range", o->sim_range_mm, "Simulator: true range in mm (default 2000)");
  cmd->add_option("--sim-unit", o->sim_unit, "Simulator: thesis unit model S1 or S2 (default S1)");
  cmd->add_option("--sim-fault", o->sim_fault,
                  "Simulator: hang-after=N | nack-every=N | stuck-busy");
  cmd->add_option("--sim-weak", o->sim_weak,
                  "Simulator: probability of a weak-return (1 cm) reading");

  auto* probe =
      cmd->add_subcommand("probe", "Check that a unit answers: status, serial number, versions");
  probe->callback([o] { do_probe(*o, false); });
  auto* info = cmd->add_subcommand("info", "probe plus the configuration registers");
  info->callback([o] { do_probe(*o, true); });

  auto* read = cmd->add_subcommand("read", "Take readings (bias-corrected once every 100)");
  read->add_option("--count", o->count, "Number of readings (default 10)")
      ->check(CLI::Range(1LL, 100'000'000LL));
  read->add_option("--rate", o->rate_hz,
                   "Readings per second (default: as fast as the unit allows)")
      ->check(in_range(0.001, 2000.0));
  read->add_flag("--no-bias-correction", o->no_bias_correction, "Never correct the receiver bias");
  read->add_option("--record", o->record, "Append true_mm,reading_cm,valid rows to this CSV");
  read->add_option("--truth-mm", o->truth_mm, "True distance for --record, mm");
  read->callback([o] { do_read(*o); });

  auto* preset =
      cmd->add_subcommand("preset", "Apply a configuration preset of the operating manual");
  preset
      ->add_option(
          "NAME", o->preset_name,
          "balanced | short-range-high-speed | default-range-higher-speed | maximum-range | "
          "high-sensitivity | low-sensitivity (or 0..5)")
      ->required()
      ->type_name("NAME");
  preset->callback([o] { do_preset(*o); });

  auto* setaddr = cmd->add_subcommand("set-address",
                                      "Move the unit to another (even) address, by serial number");
  setaddr->add_option("ADDR", o->new_address, "New 7-bit address, e.g. 0x64")
      ->required()
      ->type_name("INT");
  setaddr->add_flag("--keep-default", o->keep_default, "Keep answering 0x62 as well");
  setaddr->callback([o] { do_set_address(*o); });

  auto* ch = cmd->add_subcommand("characterize",
                                 "Fit k, b and the sigma table from a recording (thesis 3.4.2.1)");
  ch->add_option("CSV", o->csv, "Recording with columns true_mm,reading_cm[,valid]")
      ->required()
      ->type_name("FILE")
      ->check(CLI::ExistingFile);
  ch->add_option("--out", o->out, "Write the model as YAML (e.g. lidar-S1.yaml)");
  ch->add_option("--plot", o->plot,
                 "Write the figure (.svg or .png; default: next to --out as .svg)");
  ch->add_option("--unit", o->unit, "Unit name stored in the model (e.g. S1)");
  ch->callback([o] { do_characterize(*o); });

  auto* scan = cmd->add_subcommand(
      "scan",
      "List the 7-bit addresses that acknowledge (0x08-0x77, like i2cdetect); exit 4 if none");
  scan->add_option("--probe", o->probe,
                   "auto: quick write, read byte at 0x30-0x37/0x50-0x5f (i2cdetect's default); "
                   "quick; read")
      ->capture_default_str();
  scan->callback([o] { do_scan(*o); });
}

}  // namespace swarmloc::app
