// `swarmloc dxl`: bring-up tool for Dynamixel Protocol 2.0 servos (XL430-W250-T) behind a U2D2,
// or against the in-process simulator with --port sim:1,2. Thin: parse, wire, print.
#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli.hpp"
#include "signals.hpp"
#include "swarmloc/dynamixel/bus.hpp"
#include "swarmloc/dynamixel/control_table.hpp"
#include "swarmloc/dynamixel/sim/sim_bus.hpp"
#include "swarmloc/dynamixel/sim/sim_stream.hpp"
#include "swarmloc/dynamixel/trace.hpp"
#include "swarmloc/dynamixel/xl430.hpp"
#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/linux/serial_port.hpp"
#include "unit_devices.hpp"

namespace swarmloc::app {

namespace {

using dxl::Bus;
using dxl::BusOptions;
using hal::ErrorKind;
using json = nlohmann::json;
constexpr std::string_view kCmd = "dxl";

struct Options {
  std::string config;
  std::string port;
  std::uint32_t baud = 57600;
  int timeout_ms = -1;
  int retries = 2;
  int latency_ms = -1;
  bool json = false;
  bool trace = false;
  // From --config: servo.id for a command whose ID was left out, servo.zero_step for monitor.
  std::optional<int> unit_id, unit_zero_step;
};

struct Connection {
  std::unique_ptr<dxl::sim::SimBus> sim;
  std::unique_ptr<hal::ByteStream> stream;
  std::unique_ptr<Bus> bus;
  std::string wire_note;  // FTDI: " (FT232H divisor gives ... baud)", else empty
};

// The error's own kind (timeout, crc, not_found, disconnected, ...; docs/cli.md "Errors").
std::string_view kind_name(const hal::Error& e) {
  return hal::to_string(e.kind);
}

[[noreturn]] void fail(const Options& o, const hal::Error& e, int code = kExitFailure) {
  print_error(o.json, kCmd, kind_name(e), e.describe());
  exit_with(code);
}

[[noreturn]] void fail_usage(const Options& o, const std::string& message) {
  print_error(o.json, kCmd, "usage", message);
  exit_with(kExitUsage);
}

// A servo refusal: {"error":"servo","message":...,"code":N}.
void check_servo(const Options& o, const dxl::Reply& r) {
  if (r.ok()) return;
  print_error(o.json, kCmd, "servo", r.check().error().message,
              json{{"code", static_cast<int>(r.servo_error())}});
  exit_with(kExitFailure);
}

void warn_alert(const Options& o, std::uint8_t id, bool alert) {
  if (alert && !o.json)
    std::cerr << "swarmloc dxl: warning: ID " << int(id)
              << " reports a hardware error (alert bit); see `swarmloc dxl get " << int(id)
              << " hardware_error_status`, clear it with `reboot`\n";
}

std::uint8_t parse_id(const Options& o, const std::string& s, bool broadcast_ok = false) {
  try {
    const long long v = parse_integer(s, 0, 254, "ID");
    if (v == dxl::kBroadcastId && broadcast_ok) return dxl::kBroadcastId;
    if (v > dxl::kMaxId) throw CLI::ValidationError("ID", "'" + s + "' is not a servo ID (0..252)");
    return static_cast<std::uint8_t>(v);
  } catch (const CLI::ValidationError& e) {
    fail_usage(o, e.what());
  }
}

long long parse_num(const Options& o, const std::string& s, long long lo, long long hi,
                    std::string_view what) {
  try {
    return parse_integer(s, lo, hi, what);
  } catch (const CLI::ValidationError& e) {
    fail_usage(o, e.what());
  }
}

// A one-servo command's positionals with the ID in front: the user's, or servo.id of
// --config when it was left out (`n`: how many there are with the ID).
std::vector<std::string> with_id(const Options& o, std::vector<std::string> args, std::size_t n) {
  if (args.size() + 1 != n) return args;
  if (!o.unit_id)
    fail_usage(o, "the servo ID is missing: give it, or --config unit.yaml to use its servo.id");
  args.insert(args.begin(), std::to_string(*o.unit_id));
  return args;
}

// --config: the options not given on the command line from the unit's servo: section.
void apply_unit_config(const CLI::App& app, Options& o) {
  if (o.config.empty()) return;  // --port is checked by the commands that connect
  const auto cfg = load_unit_or_exit(kCmd, o.config, o.json);
  auto s = servo_settings(cfg);
  if (!s) fail(o, s.error(), kExitUsage);
  if (!given(app, "--port")) o.port = s->port;
  if (!given(app, "--baud")) o.baud = s->baud;
  if (!given(app, "--latency-ms") && s->latency_ms) o.latency_ms = *s->latency_ms;
  o.unit_id = s->id;
  o.unit_zero_step = s->zero_step;
}

const dxl::Register& parse_name(const Options& o, const std::string& name) {
  const dxl::Register* r = dxl::find_register(name);
  if (!r)
    fail_usage(
        o, "no control-table item named '" + name + "' (e.g. present_position, torque_enable, id)");
  return *r;
}

// "9600, 57600, ..., 4500000": the XL430's Baud Rate codes 0..7 (e-manual, address 8).
std::string xl430_rates() {
  std::string list;
  for (std::uint8_t code = 0; auto b = dxl::baud_from_code(code); ++code)
    list += (list.empty() ? "" : ", ") + std::to_string(*b);
  return list;
}

// --trace: every packet on stderr, stamped from the first connection of this process.
void start_trace(hal::ByteStream& stream) {
  hal::Clock& clock = hal::SystemClock::instance();
  static const hal::TimePoint origin = clock.now();
  dxl::trace_packets(stream, clock, origin, [](const std::string& line) {
    std::cerr << line << std::endl;  // flushed: the last packet before a hang is the one to see
  });
}

Connection connect(const Options& o) {
  if (o.port.empty())
    fail_usage(o,
               "--port is required: a serial port (/dev/ttyUSB0, /dev/swarmloc/dxl, a pty) "
               "or sim:ID,ID, or --config unit.yaml");
  // An XL430 listens at one of eight rates only; any other is certain silence.
  if (!dxl::code_from_baud(o.baud))
    fail_usage(o, "--baud " + std::to_string(o.baud) + " is not an XL430 rate (one of " +
                      xl430_rates() + ")");
  Connection c;
  hal::Clock& clock = hal::SystemClock::instance();
  BusOptions bo;
  bo.baud = o.baud;
  bo.retries = o.retries;
  if (o.timeout_ms >= 0) bo.fixed_timeout = std::chrono::milliseconds(o.timeout_ms);
  if (o.port.rfind("sim:", 0) == 0) {
    // In-process simulator: "sim:" = one servo with ID 1, "sim:1,2,5" = those IDs.
    c.sim = std::make_unique<dxl::sim::SimBus>();
    std::string list = o.port.substr(4);
    if (list.empty()) list = "1";
    std::size_t pos = 0;
    while (pos <= list.size()) {
      const std::size_t comma = std::min(list.find(',', pos), list.size());
      auto& s = c.sim->add(parse_id(o, list.substr(pos, comma - pos)));
      if (auto code = dxl::code_from_baud(o.baud)) s.poke(dxl::reg::baud_rate.address, 1, *code);
      pos = comma + 1;
    }
    c.stream = std::make_unique<dxl::sim::SimStream>(*c.sim, clock, o.baud);
  } else {
    auto s = hal::sys::open_serial_port(o.port, {o.baud, true, std::nullopt});
    if (!s) fail(o, s.error(), kExitNoDevice);
    c.stream = std::move(*s);
    // ftdi_sio reports the requested rate back; the chip's divisor may round it.
    if (auto ftdi = hal::sys::ftdi_baud(o.port, o.baud); ftdi.ok()) {
      c.wire_note = " (" + ftdi->describe() + ")";
      if (ftdi->off())
        std::cerr << "swarmloc dxl: warning: " << o.port << " runs at " << ftdi->wire
                  << " baud, not " << o.baud << ": " << ftdi->describe()
                  << "; more than 2 % off, servos may not understand it\n";
    }
    if (o.latency_ms >= 0) {
      bo.adapter_latency = std::chrono::milliseconds(o.latency_ms);
    } else if (auto lat = hal::sys::ftdi_latency_timer_ms(o.port); lat.ok()) {
      bo.adapter_latency = std::chrono::milliseconds(*lat);
      if (*lat > 2)
        std::cerr << "swarmloc dxl: warning: " << o.port << " is an FTDI port with a " << *lat
                  << " ms latency timer: every reply can wait that long. Set it to 1 ms with the "
                     "udev rule in udev/ or: echo 1 | sudo tee "
                     "/sys/bus/usb-serial/devices/<ttyUSBn>/latency_timer\n";
    }
  }
  if (o.trace) start_trace(*c.stream);
  c.bus = std::make_unique<Bus>(*c.stream, clock, bo);
  return c;
}

json value_json(const dxl::Reply& r, const dxl::Register* item) {
  if (r.data.size() > 4) return r.data;
  if (item && item->is_signed && item->size == r.data.size()) return r.signed_value();
  return r.value();
}

std::string physical(const dxl::Register& r, long long v) {
  if (r.unit_name.empty() || r.unit == 1.0)
    return r.unit_name.empty() ? "" : fmt::format(" {}", r.unit_name);
  return fmt::format(" ({:.4g} {})", static_cast<double>(v) * r.unit, r.unit_name);
}

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

// An unanswered instruction (sync write, broadcast, Status Return Level < 2) is on its way
// when write() returns; give it its wire time before the port is closed, so the next program
// opening the port (which flushes it) cannot cut it off.
void let_request_leave(Bus& bus) {
  hal::SystemClock::instance().sleep_for(bus.reply_window(bus.last_request_bytes(), 0, 0));
}

void print_ping(const Options& o, const dxl::PingInfo& p, json* list) {
  json j{{"id", p.id}, {"model", p.model}, {"firmware", p.firmware}};
  if (p.alert()) j["alert"] = true;
  if (list) {
    list->push_back(j);
    return;
  }
  if (o.json) {
    print_json(j, true);
  } else {
    std::cout << fmt::format("ID {:3}  model {}{}  firmware {}{}\n", p.id, p.model,
                             p.model == dxl::Xl430::kModelNumber ? " (XL430-W250)" : "", p.firmware,
                             p.alert() ? "  ALERT: hardware error" : "");
  }
}

// The Baud Rate (8) item's rates, code 0..7.
std::vector<std::uint32_t> xl430_bauds() {
  std::vector<std::uint32_t> rates;
  for (std::uint8_t code = 0; auto b = dxl::baud_from_code(code); ++code) rates.push_back(*b);
  return rates;
}

// `scan --all-bauds`: one broadcast ping per rate. Each servo answers in its ID's slot (e-manual
// "Ping": devices answer in their arranged order), so a rate costs the slots up to --max-id
// (at 9600 baud 15 ms per ID, at 1 Mbit/s 0.6 ms), never one ping per ID.
void scan_all_bauds(const Options& o, std::uint8_t max_id) {
  const auto t0 = std::chrono::steady_clock::now();
  json list = json::array();
  std::vector<std::uint32_t> answered;  // the rates at which some servo answered
  Connection sim;  // sim: one bus whose servos keep --baud; only the line rate changes
  if (o.port.rfind("sim:", 0) == 0) sim = connect(o);
  for (const std::uint32_t baud : xl430_bauds()) {
    Options ob = o;
    ob.baud = baud;
    Connection real;
    if (sim.bus) {
      static_cast<dxl::sim::SimStream&>(*sim.stream).set_baud(baud);
      auto bo = sim.bus->options();
      bo.baud = baud;
      sim.bus->set_options(bo);
    } else {
      // An adapter that cannot make a rate (4.5 Mbit/s on some) is skipped, not fatal.
      auto probe = hal::sys::open_serial_port(o.port, {baud, true, std::nullopt});
      if (!probe && probe.error().kind == ErrorKind::unsupported) {
        std::cerr << "swarmloc dxl: " << baud << " baud skipped: " << probe.error().describe()
                  << "\n";
        continue;
      }
      if (!probe) fail(o, probe.error(), kExitNoDevice);
      probe->reset();  // closed: connect() opens it again, with the latency checks
      real = connect(ob);
    }
    Bus& bus = sim.bus ? *sim.bus : *real.bus;
    auto r = bus.scan(max_id);
    if (!r) fail(o, r.error());
    if (!o.json) std::cout << fmt::format("{:>8} baud{}\n", baud, r->empty() ? "  -" : "");
    for (const auto& p : *r) {
      if (!o.json) std::cout << "    ";
      print_ping(ob, p, o.json ? &list : nullptr);
      if (o.json) list.back()["baud"] = baud;
    }
    if (!r->empty()) answered.push_back(baud);
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (o.json)
    print_json(list, true);
  else if (answered.empty())
    std::cout << fmt::format(
        "no servo answered at any XL430 rate ({:.1f} s): check the servo "
        "power and the TTL cable, or a servo set to Protocol 1.0\n",
        s);
  else
    std::cout << fmt::format("({:.1f} s) use --baud {} for the servos found\n", s,
                             answered.size() == 1 ? std::to_string(answered[0]) : "RATE");
  if (answered.empty()) exit_with(kExitNotFound);
}

void add_scan(CLI::App* app, const std::shared_ptr<Options>& o) {
  auto* scan = app->add_subcommand("scan", "broadcast ping: list every servo on the bus");
  auto max_id = std::make_shared<int>(dxl::kMaxId);
  auto all_bauds = std::make_shared<bool>(false);
  scan->add_option("--max-id", *max_id, "highest ID to wait for")
      ->capture_default_str()
      ->check(CLI::Range(0, 252));
  scan->add_flag("--all-bauds", *all_bauds,
                 "scan every XL430 rate (9600 57600 115200 1M 2M 3M 4M 4.5M) instead of --baud "
                 "(sim: the simulated servos stay at --baud)");
  scan->callback([o, max_id, all_bauds] {
    if (*all_bauds) return scan_all_bauds(*o, static_cast<std::uint8_t>(*max_id));
    auto c = connect(*o);
    auto r = c.bus->scan(static_cast<std::uint8_t>(*max_id));
    if (!r) fail(*o, r.error());
    json list = json::array();
    for (const auto& p : *r) print_ping(*o, p, o->json ? &list : nullptr);
    if (o->json)
      print_json(list, true);
    else if (r->empty())
      std::cout << "no servo answered at " << o->baud << " baud" << c.wire_note
                << ": check the servo power and the TTL cable, then try the other rates "
                   "(9600 57600 115200 1000000 2000000 3000000 4000000 4500000) or "
                   "scan --all-bauds\n";
    if (r->empty()) exit_with(kExitNotFound);
  });
}

void add_ping(CLI::App* app, const std::shared_ptr<Options>& o) {
  auto* ping = app->add_subcommand("ping", "ping one servo");
  auto id_s = std::make_shared<std::vector<std::string>>();
  ping->add_option("ID", *id_s, "servo ID, 0..252 (`scan` lists them)" + config_default("servo.id"))
      ->expected(1)
      ->type_name("INT");
  ping->callback([o, id_s] {
    const auto id = parse_id(*o, with_id(*o, *id_s, 1)[0]);
    auto c = connect(*o);
    auto p = c.bus->ping(id);
    if (!p) fail(*o, p.error());
    print_ping(*o, *p, nullptr);
  });
}

void add_read(CLI::App* app, const std::shared_ptr<Options>& o) {
  auto* read = app->add_subcommand("read", "read LEN bytes at ADDR");
  auto args = std::make_shared<std::vector<std::string>>();
  read->add_option("ID ADDR LEN", *args,
                   "servo ID (0..252; may be left out with --config: servo.id), control-table "
                   "address, number of bytes (decimal or 0x..)")
      ->required()
      ->expected(2, 3)
      ->type_name("INT");
  read->callback([o, args] {
    *args = with_id(*o, *args, 3);
    const auto id = parse_id(*o, (*args)[0]);
    const auto addr = static_cast<std::uint16_t>(
        parse_num(*o, (*args)[1], 0, dxl::kControlTableSize - 1, "ADDR"));
    const auto len = static_cast<std::uint16_t>(parse_num(*o, (*args)[2], 1, 1000, "LEN"));
    auto c = connect(*o);
    auto r = c.bus->read(id, addr, len);
    if (!r) fail(*o, r.error());
    check_servo(*o, *r);
    warn_alert(*o, id, r->alert());
    const dxl::Register* item = dxl::find_register_at(addr);
    if (item && item->size != len) item = nullptr;
    json j{{"id", id}, {"address", addr}, {"length", len}, {"value", value_json(*r, item)}};
    if (item) j["name"] = item->name;
    if (r->alert()) j["alert"] = true;
    if (o->json)
      print_json(j, true);
    else
      std::cout << j["value"].dump() << (item ? "  (" + std::string(item->name) + ")" : "") << "\n";
  });
}

void add_write(CLI::App* app, const std::shared_ptr<Options>& o) {
  auto* write = app->add_subcommand("write", "write VALUE (LEN = 1, 2 or 4 bytes) at ADDR");
  auto wargs = std::make_shared<std::vector<std::string>>();
  write
      ->add_option("ID ADDR LEN VALUE", *wargs,
                   "servo ID (0..252, 254 broadcast; may be left out with --config: servo.id), "
                   "control-table address, 1, 2 or 4 bytes, the value (decimal or 0x..)")
      ->required()
      ->expected(3, 4)
      ->type_name("INT");
  write->callback([o, wargs] {
    *wargs = with_id(*o, *wargs, 4);
    const auto id = parse_id(*o, (*wargs)[0], true);
    const auto addr = static_cast<std::uint16_t>(
        parse_num(*o, (*wargs)[1], 0, dxl::kControlTableSize - 1, "ADDR"));
    const auto len = parse_num(*o, (*wargs)[2], 1, 4, "LEN");
    if (len == 3) fail_usage(*o, "LEN must be 1, 2 or 4");
    const long long lo = -(1LL << (8 * len - 1)), hi = (1LL << (8 * len)) - 1;
    const auto value = parse_num(*o, (*wargs)[3], lo, hi, "VALUE");
    std::vector<std::uint8_t> data;
    dxl::put_le(data, static_cast<std::uint32_t>(value), static_cast<std::size_t>(len));
    auto c = connect(*o);
    auto r = c.bus->write(id, addr, data);
    if (!r) fail(*o, r.error());
    if (!r->confirmed) let_request_leave(*c.bus);
    check_servo(*o, *r);
    warn_alert(*o, id, r->alert());
    json j{{"id", id},
           {"address", addr},
           {"length", len},
           {"value", value},
           {"confirmed", r->confirmed}};
    if (o->json)
      print_json(j, true);
    else
      std::cout << "ok"
                << (r->confirmed ? "" : " (not confirmed: broadcast or status return level < 2)")
                << "\n";
  });
}

void add_get(CLI::App* app, const std::shared_ptr<Options>& o) {
  auto* get = app->add_subcommand("get", "read a control-table item by name");
  auto gargs = std::make_shared<std::vector<std::string>>();
  get->add_option("ID NAME", *gargs,
                  "servo ID (0..252; may be left out with --config: servo.id) and control-table "
                  "item (e.g. present_position, id)")
      ->required()
      ->expected(1, 2);
  get->callback([o, gargs] {
    *gargs = with_id(*o, *gargs, 2);
    const auto id = parse_id(*o, (*gargs)[0]);
    const auto& item = parse_name(*o, (*gargs)[1]);
    auto c = connect(*o);
    auto r = c.bus->read(id, item.address, item.size);
    if (!r) fail(*o, r.error());
    check_servo(*o, *r);
    warn_alert(*o, id, r->alert());
    const long long v = item.is_signed ? r->signed_value() : static_cast<long long>(r->value());
    json j{{"id", id},
           {"name", item.name},
           {"address", item.address},
           {"length", item.size},
           {"value", v}};
    if (r->alert()) j["alert"] = true;
    if (o->json) {
      print_json(j, true);
      return;
    }
    std::cout << item.name << " = " << v << physical(item, v);
    if (item.address == dxl::reg::hardware_error_status.address)
      std::cout << "  [" << dxl::HardwareError{static_cast<std::uint8_t>(v)}.describe() << "]";
    if (item.address == dxl::reg::operating_mode.address && dxl::is_valid_operating_mode(v))
      std::cout << "  [" << dxl::to_string(static_cast<dxl::OperatingMode>(v)) << "]";
    if (item.address == dxl::reg::baud_rate.address)
      if (auto b = dxl::baud_from_code(static_cast<std::uint8_t>(v)))
        std::cout << "  [" << *b << " baud]";
    std::cout << "\n";
  });
}

// Two servos on one ID both answer every packet to it, and the replies collide on the wire
// (e-manual, ID: "a unique ID is required"); the collision is easy to make and hard to undo
// (both then need the cable pulled from one of them), so a taken ID is refused.
void refuse_taken_id(const Options& o, Bus& bus, std::uint8_t id, std::uint8_t new_id) {
  auto p = bus.ping(new_id);
  if (!p && p.error().kind == ErrorKind::timeout) return;  // nobody there: the ID is free
  const std::string who =
      p ? "a servo (model " + std::to_string(p->model) + ") already answers at ID " +
              std::to_string(new_id)
        : "something answers at ID " + std::to_string(new_id) + " (" + p.error().describe() + ")";
  fail_usage(o, "refusing to set ID " + std::to_string(id) + " to " + std::to_string(new_id) +
                    ": " + who +
                    "; two servos on one ID garble every reply. Choose a free ID (`scan` lists "
                    "the taken ones), or add --force");
}

void add_set(CLI::App* app, const std::shared_ptr<Options>& o) {
  auto* set = app->add_subcommand(
      "set", "write a control-table item by name (checks range and the EEPROM lock)");
  auto sargs = std::make_shared<std::vector<std::string>>();
  set->add_option("ID NAME VALUE", *sargs,
                  "servo ID (0..252; may be left out with --config: servo.id), control-table "
                  "item (e.g. torque_enable) and its value")
      ->required()
      ->expected(2, 3);
  auto force = std::make_shared<bool>(false);
  set->add_flag("--force", *force,
                "set id even when a servo already answers at the new ID (two servos on one ID "
                "garble every reply to it)");
  set->callback([o, sargs, force] {
    *sargs = with_id(*o, *sargs, 3);
    const auto id = parse_id(*o, (*sargs)[0]);
    const auto& item = parse_name(*o, (*sargs)[1]);
    const auto value = parse_num(*o, (*sargs)[2], item.min, item.max, item.name);
    auto c = connect(*o);
    if (item.address == dxl::reg::id.address && value != id && !*force)
      refuse_taken_id(*o, *c.bus, id, static_cast<std::uint8_t>(value));
    dxl::Xl430 servo(*c.bus, id);
    if (auto s = servo.write(item, value); !s) {
      const auto& e = s.error();
      if (servo.last_servo_error() != dxl::ServoError::none) {
        print_error(o->json, kCmd, "servo", e.message,
                    json{{"code", static_cast<int>(servo.last_servo_error())}});
        exit_with(kExitFailure);
      }
      fail(*o, e);
    }
    warn_alert(*o, id, servo.alert());
    json j{{"id", id},
           {"name", item.name},
           {"address", item.address},
           {"length", item.size},
           {"value", value}};
    // The servo switches rate as soon as it has answered: say what the next command needs.
    std::optional<std::uint32_t> next_baud;
    if (item.address == dxl::reg::baud_rate.address)
      next_baud = dxl::baud_from_code(static_cast<std::uint8_t>(value));
    if (next_baud) j["next_baud"] = *next_baud;
    if (o->json) {
      print_json(j, true);
      return;
    }
    std::cout << item.name << " = " << value << physical(item, value) << "\n";
    if (next_baud)
      std::cout << "ID " << int(id) << " now listens at " << *next_baud
                << " baud: run the next command with --baud " << *next_baud << "\n";
  });
}

void add_sync_read(CLI::App* app, const std::shared_ptr<Options>& o) {
  auto* sread =
      app->add_subcommand("sync-read", "read one item from several servos in one transaction");
  auto srargs = std::make_shared<std::vector<std::string>>();
  auto fast = std::make_shared<bool>(false);
  sread
      ->add_option("NAME ID...", *srargs,
                   "control-table item (e.g. present_position), then one or more servo IDs")
      ->required()
      ->expected(2, 253);
  sread->add_flag("--fast", *fast, "use Fast Sync Read (0x8A, firmware 45+)");
  sread->callback([o, srargs, fast] {
    const auto& item = parse_name(*o, (*srargs)[0]);
    std::vector<std::uint8_t> ids;
    for (std::size_t i = 1; i < srargs->size(); ++i) ids.push_back(parse_id(*o, (*srargs)[i]));
    auto c = connect(*o);
    auto r = *fast ? c.bus->fast_sync_read(item.address, item.size, ids)
                   : c.bus->sync_read(item.address, item.size, ids);
    if (!r) fail(*o, r.error());
    json list = json::array();
    bool all_ok = true;
    for (const auto& res : *r) {
      json j{{"id", res.id}};
      if (!res.reply.ok()) {
        all_ok = false;
        j["error"] = kind_name(res.reply.error());
        j["message"] = res.reply.error().describe();
      } else if (!res.reply->ok()) {
        all_ok = false;
        j["error"] = "servo";
        j["message"] = res.reply->check().error().message;
        j["code"] = static_cast<int>(res.reply->servo_error());
      } else {
        j["value"] = value_json(*res.reply, &item);
        if (res.reply->alert()) j["alert"] = true;
      }
      list.push_back(j);
    }
    if (o->json) {
      print_json(list, true);
    } else {
      for (const auto& j : list)
        std::cout << fmt::format("ID {:3}  {}\n", j["id"].get<int>(),
                                 j.contains("value")
                                     ? item.name.data() + std::string(" = ") + j["value"].dump()
                                     : j["message"].get<std::string>());
    }
    if (!all_ok) exit_with(kExitFailure);
  });
}

// `set` reads torque_enable before an EEPROM write; a sync write to a locked EEPROM item is
// dropped by the servo without a status packet, so the same check is made for every ID.
void refuse_locked_eeprom(const Options& o, Bus& bus, const dxl::Register& item,
                          const std::vector<dxl::SyncWriteItem>& items) {
  std::string locked;
  for (const auto& it : items) {
    dxl::Xl430 servo(bus, it.id);
    auto torque = servo.read(dxl::reg::torque_enable);
    if (!torque) fail(o, torque.error());
    if (*torque != 0) locked += (locked.empty() ? "" : ", ") + std::to_string(it.id);
  }
  if (!locked.empty())
    fail_usage(o, "refusing to sync-write " + std::string(item.name) + " (EEPROM, address " +
                      std::to_string(item.address) + "): torque is on at ID " + locked +
                      ", so the EEPROM is locked and the servo would drop the write without a "
                      "word; set torque_enable 0 first");
}

void add_sync_write(CLI::App* app, const std::shared_ptr<Options>& o) {
  auto* swrite =
      app->add_subcommand("sync-write", "write one item on several servos: NAME ID=VALUE...");
  auto swargs = std::make_shared<std::vector<std::string>>();
  swrite
      ->add_option("NAME ID=VALUE...", *swargs,
                   "control-table item (e.g. goal_position), then ID=VALUE for each servo")
      ->required()
      ->expected(2, 253);
  swrite->callback([o, swargs] {
    const auto& item = parse_name(*o, (*swargs)[0]);
    if (!item.writable()) fail_usage(*o, std::string(item.name) + " is read-only");
    std::vector<dxl::SyncWriteItem> items;
    for (std::size_t i = 1; i < swargs->size(); ++i) {
      const std::string& a = (*swargs)[i];
      const auto eq = a.find('=');
      if (eq == std::string::npos) fail_usage(*o, "'" + a + "' is not ID=VALUE");
      dxl::SyncWriteItem it;
      it.id = parse_id(*o, a.substr(0, eq));
      const auto v = parse_num(*o, a.substr(eq + 1), item.min, item.max, item.name);
      // The checks of `set` (an XL430 operating mode, ...): no servo answers a sync write, so
      // a value it refuses would be lost without a word.
      if (auto st = dxl::validate_write(item, v); !st) fail_usage(*o, st.error().message);
      dxl::put_le(it.data, static_cast<std::uint32_t>(v), item.size);
      items.push_back(std::move(it));
    }
    auto c = connect(*o);
    if (item.area() == dxl::Area::eeprom) refuse_locked_eeprom(*o, *c.bus, item, items);
    if (auto s = c.bus->sync_write(item.address, item.size, items); !s) fail(*o, s.error());
    let_request_leave(*c.bus);
    if (o->json)
      print_json(json{{"name", item.name}, {"count", items.size()}}, true);
    else
      std::cout << "ok (sync write is never answered; read back to check)\n";
  });
}

void add_reboot(CLI::App* app, const std::shared_ptr<Options>& o) {
  auto* reboot = app->add_subcommand("reboot", "reboot a servo (clears a hardware-error shutdown)");
  auto rid = std::make_shared<std::vector<std::string>>();
  reboot->add_option("ID", *rid, "servo ID, 0..252 (254: every servo)" + config_default("servo.id"))
      ->expected(1)
      ->type_name("INT");
  reboot->callback([o, rid] {
    const auto id = parse_id(*o, with_id(*o, *rid, 1)[0], true);
    auto c = connect(*o);
    auto r = c.bus->reboot(id);
    if (!r) fail(*o, r.error());
    if (!r->confirmed) let_request_leave(*c.bus);
    check_servo(*o, *r);
    if (o->json)
      print_json(json{{"id", id}, {"rebooted", true}}, true);
    else
      std::cout << "ok\n";
  });
}

// One servo's line of `dxl monitor`, in the control table's units (e-manual: 0.229 rpm,
// 0.1 %, 0.1 V per step).
void print_sample(const Options& o, double t, const dxl::IdResult& res, const dxl::AngleMap& map) {
  if (!res.reply.ok() || !res.reply->ok()) {
    const std::string msg =
        res.reply.ok() ? res.reply->check().error().message : res.reply.error().describe();
    if (o.json)
      print_json(json{{"t", t},
                      {"id", res.id},
                      {"error", res.reply.ok() ? "servo" : kind_name(res.reply.error())},
                      {"message", msg}},
                 true);
    else
      std::cout << fmt::format("{:8.3f}  {:3}  {}\n", t, res.id, msg);
    return;
  }
  const auto fb = dxl::decode_feedback(res.reply->data, res.reply->alert());
  const double velocity_rpm = fb.velocity * dxl::reg::present_velocity.unit;
  const double load_percent = fb.load * dxl::reg::present_load.unit;
  const double voltage_v = fb.input_voltage * dxl::reg::present_input_voltage.unit;
  if (o.json) {
    print_json(json{{"t", t},
                    {"id", res.id},
                    {"position", fb.position},
                    {"angle_rad", map.to_rad(fb.position)},
                    {"velocity_rpm", velocity_rpm},
                    {"load_percent", load_percent},
                    {"temperature_c", fb.temperature},
                    {"voltage_v", voltage_v},
                    {"alert", fb.alert}},
               true);
  } else {
    std::cout << fmt::format("{:8.3f}  {:3}  {:8}  {:10.4f}  {:13.2f}  {:7.1f}  {:7}  {:10.1f}{}\n",
                             t, res.id, fb.position, map.to_rad(fb.position), velocity_rpm,
                             load_percent, fb.temperature, voltage_v, fb.alert ? "  ALERT" : "");
  }
}

void add_monitor(CLI::App* app, const std::shared_ptr<Options>& o) {
  auto* monitor =
      app->add_subcommand("monitor", "stream position/velocity/load/temperature/voltage");
  auto margs = std::make_shared<std::vector<std::string>>();
  auto rate = std::make_shared<double>(10.0);
  auto count = std::make_shared<int>(0);
  auto zero = std::make_shared<int>(dxl::kDefaultZeroStep);
  monitor
      ->add_option("ID...", *margs, "one or more servo IDs (0..252)" + config_default("servo.id"))
      ->expected(1, 253)
      ->type_name("INT");
  monitor
      ->add_option("--zero-step", *zero,
                   "encoder step of 0 rad (per-unit calibration, e.g. 2037)" +
                       config_default("servo.zero_step or its characterization"))
      ->capture_default_str()
      ->check(CLI::Range(0, 4095));
  monitor->add_option("--rate-hz", *rate, "samples per second")
      ->capture_default_str()
      ->check(in_range(0.1, 1000.0));
  monitor->add_option("--count", *count, "stop after N samples (0 = until Ctrl-C)");
  monitor->callback([o, margs, rate, count, zero, monitor] {
    std::vector<std::uint8_t> ids;
    for (const auto& s : margs->empty() ? with_id(*o, {}, 1) : *margs)
      ids.push_back(parse_id(*o, s));
    if (!given(*monitor, "--zero-step") && o->unit_zero_step) *zero = *o->unit_zero_step;
    auto c = connect(*o);
    hal::Clock& clock = hal::SystemClock::instance();
    const auto& stop_requested = stop_on_signals();
    const auto period =
        std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double>(1.0 / *rate));
    auto next = clock.now();
    const auto t0 = next;
    if (!o->json)
      std::cout
          << "    t[s]   ID  position  angle[rad]  velocity[rpm]  load[%]  temp[C]  voltage[V]\n";
    for (int n = 0; (*count == 0 || n < *count) && !stop_requested; ++n) {
      auto r = c.bus->sync_read(dxl::kFeedbackAddress, dxl::kFeedbackLength, ids);
      if (!r) fail(*o, r.error());
      const double t = std::chrono::duration<double>(clock.now() - t0).count();
      for (const auto& res : *r) print_sample(*o, t, res, dxl::AngleMap(*zero));
      std::cout.flush();
      next += period;
      clock.sleep_until(next);
    }
  });
}

void add_bench(CLI::App* app, const std::shared_ptr<Options>& o) {
  auto* bench = app->add_subcommand("bench", "round trips/s and CPU time per transaction");
  auto bargs = std::make_shared<std::vector<std::string>>();
  auto iterations = std::make_shared<int>(1000);
  bench->add_option("ID...", *bargs, "one or more servo IDs (0..252)" + config_default("servo.id"))
      ->expected(1, 253)
      ->type_name("INT");
  bench->add_option("--count", *iterations, "transactions per measurement")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000000));
  bench->callback([o, bargs, iterations] {
    std::vector<std::uint8_t> ids;
    for (const auto& s : bargs->empty() ? with_id(*o, {}, 1) : *bargs)
      ids.push_back(parse_id(*o, s));
    auto c = connect(*o);
    hal::Clock& clock = hal::SystemClock::instance();
    json results = json::array();
    auto measure = [&](const std::string& what, auto&& txn) {
      int failures = 0;
      const double cpu0 = cpu_seconds();
      const auto t0 = clock.now();
      for (int i = 0; i < *iterations; ++i) failures += txn() ? 0 : 1;
      const double wall = std::chrono::duration<double>(clock.now() - t0).count();
      const double cpu = cpu_seconds() - cpu0;
      const double n = *iterations;
      json j{{"transaction", what},       {"count", *iterations},
             {"failures", failures},      {"round_trips_per_s", n / wall},
             {"wall_us", wall / n * 1e6}, {"cpu_us", cpu / n * 1e6}};
      if (!o->json)
        std::cout << fmt::format(
            "{:28} {:9.0f} round trips/s  {:8.1f} us wall  {:6.2f} us CPU per transaction  ({} "
            "failed)\n",
            what, n / wall, wall / n * 1e6, cpu / n * 1e6, failures);
      results.push_back(j);
    };
    measure("read 4 bytes ID " + std::to_string(ids[0]), [&] {
      auto r = c.bus->read(ids[0], dxl::reg::present_position.address, 4);
      return r.ok() && r->ok();
    });
    measure("sync read 4 bytes x " + std::to_string(ids.size()) + " IDs", [&] {
      auto r = c.bus->sync_read(dxl::reg::present_position.address, 4, ids);
      if (!r) return false;
      for (const auto& x : *r)
        if (!x.reply.ok()) return false;
      return true;
    });
    if (o->json) print_json(results, true);
    if (o->port.rfind("sim:", 0) == 0 && !o->json)
      std::cout << "(sim: runs the simulator in this process, so its CPU time is included)\n";
  });
}

// The value of `v` counts of `r` in its unit, rounded to 6 significant digits so that
// 120 x 0.1 V prints as 12, not 12.000000000000002.
double physical_value(const dxl::Register& r, std::int64_t v) {
  return std::stod(fmt::format("{:.6g}", static_cast<double>(v) * r.unit));
}

// "0.229 rpm", "2 us", "pulse"; "" for plain numbers, codes, modes and bit fields.
std::string unit_text(const dxl::Register& r) {
  if (!dxl::has_physical_unit(r)) return "";
  return r.unit == 1.0 ? std::string(r.unit_name) : fmt::format("{} {}", r.unit, r.unit_name);
}

// The values an enumerated item (a code or a mode) can take, with their meaning.
json item_values(const dxl::Register& r) {
  if (r.unit_name != "code" && r.unit_name != "mode") return nullptr;
  json values = json::array();
  for (std::int64_t v = r.min; v <= r.max; ++v)
    if (auto m = dxl::meaning(r, v); m.rfind("not ", 0) != 0)
      values.push_back({{"value", v}, {"meaning", m}});
  return values;
}

json item_json(const dxl::Register& r) {
  const bool rw = r.writable();
  return {{"name", r.name},
          {"address", r.address},
          {"size", r.size},
          {"access", rw ? "RW" : "R"},
          {"area", r.area() == dxl::Area::eeprom ? "EEPROM" : "RAM"},
          {"signed", r.is_signed},
          // A range and a factory value belong to what can be written; read-only items are
          // identity or measurements.
          {"min", rw ? json(r.min) : json(nullptr)},
          {"max", rw ? json(r.max) : json(nullptr)},
          {"default", rw ? json(r.initial) : json(nullptr)},
          {"unit", dxl::has_physical_unit(r) ? json(r.unit_name) : json(nullptr)},
          {"unit_scale", dxl::has_physical_unit(r) ? json(r.unit) : json(nullptr)},
          {"values", item_values(r)}};
}

void add_items(CLI::App* app, const std::shared_ptr<Options>& o) {
  auto* items = app->add_subcommand(
      "items", "list every XL430 control-table item: address, size, access, range, unit");
  items->callback([o] {
    const auto table = dxl::xl430_control_table();
    if (o->json) {
      json list = json::array();
      for (const auto& r : table) list.push_back(item_json(r));
      print_json(list, true);
      return;
    }
    std::cout << fmt::format("{:>4} {:>4}  {:<6}  {:<2}  {:<23} {:<19} {:>7}  {}\n", "ADDR", "SIZE",
                             "AREA", "RW", "NAME", "RANGE", "DEFAULT", "UNIT");
    for (const auto& r : table) {
      const bool rw = r.writable();
      std::string line =
          fmt::format("{:>4} {:>4}  {:<6}  {:<2}  {:<23} {:<19} {:>7}  {}", r.address, r.size,
                      r.area() == dxl::Area::eeprom ? "EEPROM" : "RAM", rw ? "RW" : "R", r.name,
                      rw ? fmt::format("{}..{}", r.min, r.max) : "-",
                      rw ? std::to_string(r.initial) : "-", unit_text(r));
      line.erase(line.find_last_not_of(' ') + 1);
      std::cout << line << "\n";
    }
    for (const auto& r : table) {
      const json values = item_values(r);
      if (values.is_null()) continue;
      std::string line;
      for (const auto& v : values)
        line += fmt::format("{}{} {}", line.empty() ? "" : ", ", v["value"].get<int>(),
                            v["meaning"].get<std::string>());
      std::cout << r.name << ": " << line << "\n";
    }
    std::cout << "EEPROM items (0..63) are writable only while torque_enable = 0; "
                 "signed items are two's complement.\n";
  });
}

// The table as the blocks one read each can fetch: items closer than 16 bytes share a block
// (the reserved bytes between them read as 0), so EEPROM+RAM is one read and the two Indirect
// Address/Data ranges are one read each.
std::vector<std::pair<std::uint16_t, std::uint16_t>> table_blocks() {
  std::vector<std::pair<std::uint16_t, std::uint16_t>> blocks;  // [start, end)
  for (const auto& r : dxl::xl430_control_table()) {
    if (!blocks.empty() && r.address <= blocks.back().second + 16)
      blocks.back().second = std::max(blocks.back().second, r.end());
    else
      blocks.emplace_back(r.address, r.end());
  }
  return blocks;
}

void print_dump_item(const dxl::Register& r, std::int64_t v, json* list) {
  const bool phys = dxl::has_physical_unit(r);
  const std::string m = dxl::meaning(r, v);
  if (list) {
    list->push_back({{"name", r.name},
                     {"address", r.address},
                     {"size", r.size},
                     {"value", v},
                     {"physical", phys ? json(physical_value(r, v)) : json(nullptr)},
                     {"unit", phys ? json(r.unit_name) : json(nullptr)},
                     {"meaning", m.empty() ? json(nullptr) : json(m)}});
    return;
  }
  std::string shown = phys ? fmt::format("{} {}", physical_value(r, v), r.unit_name) : "";
  if (!m.empty()) shown += (shown.empty() ? "" : "  ") + ("[" + m + "]");
  std::string line = fmt::format("{:>4}  {:<23} {:>11}  {}", r.address, r.name, v, shown);
  line.erase(line.find_last_not_of(' ') + 1);
  std::cout << line << "\n";
}

void add_dump(CLI::App* app, const std::shared_ptr<Options>& o) {
  auto* dump = app->add_subcommand(
      "dump", "read and decode every control-table item of one servo (three block reads)");
  auto id_s = std::make_shared<std::string>();
  dump->add_option("ID", *id_s, "servo ID (0..252)")->required()->type_name("INT");
  dump->callback([o, id_s] {
    const auto id = parse_id(*o, *id_s);
    auto c = connect(*o);
    json items = json::array();
    bool alert = false;
    if (!o->json)
      std::cout << fmt::format("{:>4}  {:<23} {:>11}  {}\n", "ADDR", "NAME", "VALUE", "MEANING");
    for (const auto& [start, end] : table_blocks()) {
      auto r = c.bus->read(id, start, static_cast<std::uint16_t>(end - start));
      if (!r) fail(*o, r.error());
      check_servo(*o, *r);
      alert = alert || r->alert();
      for (const auto& item : dxl::xl430_control_table())
        if (auto v = dxl::item_value(item, r->data, start))
          print_dump_item(item, *v, o->json ? &items : nullptr);
    }
    warn_alert(*o, id, alert);
    if (o->json) {
      json j{{"id", id}, {"items", items}};
      if (alert) j["alert"] = true;
      print_json(j, true);
    }
  });
}

}  // namespace

void register_dxl(CLI::App& root) {
  auto o = std::make_shared<Options>();
  auto* app = root.add_subcommand(
      "dxl", "Dynamixel Protocol 2.0 bring-up: scan, read/write the control table, monitor, bench");
  app->add_option("--config", o->config,
                  "unit.yaml: --port, --baud, --latency-ms and the servo ID from its servo: "
                  "section (options given here win)")
      ->check(CLI::ExistingFile);
  app->add_option("--port", o->port,
                  "serial port (/dev/ttyUSB0, /dev/swarmloc/dxl, a pty) or sim:ID,ID; needed "
                  "by every command but items" +
                      config_default("servo.endpoint's path, sim:<servo.id> for sim:"));
  app->add_option("--baud", o->baud,
                  "baud rate (57600 is the XL430 factory setting)" +
                      config_default("servo.endpoint's ?baud="))
      ->capture_default_str();
  app->add_option("--timeout-ms", o->timeout_ms,
                  "fixed reply timeout (default: computed from baud, sizes and latency)")
      ->default_str("");
  app->add_option("--retries", o->retries, "extra attempts after a timeout or corrupt reply")
      ->capture_default_str()
      ->check(CLI::Range(0, 20));
  app->add_option("--latency-ms", o->latency_ms,
                  "adapter latency (default: read from the FTDI latency timer)" +
                      config_default("servo.endpoint's &latency_ms="))
      ->default_str("");
  app->add_flag("--json", o->json, "machine-readable output");
  app->add_flag("--trace", o->trace,
                "hex dump of every packet sent and received on stderr, with time and header");
  app->require_subcommand(1);
  // Runs once the command line is parsed (after --help), before the subcommand's callback.
  app->parse_complete_callback([app, o] { apply_unit_config(*app, *o); });
  add_scan(app, o);
  add_ping(app, o);
  add_read(app, o);
  add_write(app, o);
  add_get(app, o);
  add_set(app, o);
  add_sync_read(app, o);
  add_sync_write(app, o);
  add_reboot(app, o);
  add_monitor(app, o);
  add_bench(app, o);
  add_items(app, o);
  add_dump(app, o);
}

}  // namespace swarmloc::app
