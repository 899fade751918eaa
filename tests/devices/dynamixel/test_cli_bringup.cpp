// The bring-up discoverability commands of `swarmloc dxl` (the Dynamixel Wizard's item list,
// scan over every rate, the packet trace) end to end, in process.
#include <catch2/catch.hpp>

#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "dxl_cli_run.hpp"
#include "output.hpp"
#include "swarmloc/dynamixel/control_table.hpp"
#include "swarmloc/dynamixel/sim/sim_bus.hpp"
#include "swarmloc/dynamixel/sim/sim_server.hpp"
#include "swarmloc/hal/linux/serial_port.hpp"

namespace {

using nlohmann::json;
using namespace swarmloc::dxl;

using Run = swarmloc::test::DxlRun;

Run run(std::vector<std::string> args) {
  return swarmloc::test::run_dxl(std::move(args));
}

const json* item(const json& list, std::string_view name) {
  for (const auto& i : list)
    if (i["name"] == name) return &i;
  return nullptr;
}

}  // namespace

TEST_CASE("dxl items lists the driver's whole control table without a port") {
  auto r = run({"dxl", "--json", "items"});
  REQUIRE(r.code == 0);
  const json list = r.j();
  CHECK(list.size() == xl430_control_table().size());
  const json* pos = item(list, "present_position");
  REQUIRE(pos);
  CHECK(*pos == json{{"name", "present_position"},
                     {"address", 132},
                     {"size", 4},
                     {"access", "R"},
                     {"area", "RAM"},
                     {"signed", true},
                     {"min", nullptr},
                     {"max", nullptr},
                     {"default", nullptr},
                     {"unit", "pulse"},
                     {"unit_scale", 1.0},
                     {"values", nullptr}});
  const json* rdt = item(list, "return_delay_time");
  REQUIRE(rdt);
  CHECK((*rdt)["area"] == "EEPROM");
  CHECK((*rdt)["access"] == "RW");
  CHECK((*rdt)["max"] == 254);
  CHECK((*rdt)["default"] == 250);
  CHECK((*rdt)["unit_scale"] == 2.0);
  const json* baud = item(list, "baud_rate");
  REQUIRE(baud);
  REQUIRE((*baud)["values"].size() == 8);
  CHECK((*baud)["values"][7] == json{{"value", 7}, {"meaning", "4500000 baud"}});
  CHECK((*item(list, "operating_mode"))["values"].size() == 4);
  CHECK(item(list, "indirect_data_56"));

  auto text = run({"dxl", "items"});
  REQUIRE(text.code == 0);
  CHECK(text.out.find("ADDR SIZE") == 0);
  CHECK(text.out.find(" 132    4  RAM     R   present_position") != std::string::npos);
  CHECK(text.out.find("baud_rate: 0 9600 baud, 1 57600 baud") != std::string::npos);
}

TEST_CASE("dxl without --port says so, except for items") {
  auto r = run({"dxl", "--json", "ping", "1"});
  CHECK(r.code == swarmloc::app::kExitUsage);
  CHECK(r.j()["message"].get<std::string>().find("--port is required") != std::string::npos);
}

TEST_CASE("dxl dump reads and decodes every item of a servo") {
  auto r = run({"dxl", "--port", "sim:3", "--json", "dump", "3"});
  REQUIRE(r.code == 0);
  const json j = r.j();
  CHECK(j["id"] == 3);
  const json& items = j["items"];
  CHECK(items.size() == xl430_control_table().size());
  CHECK(*item(items, "id") == json{{"name", "id"},
                                   {"address", 7},
                                   {"size", 1},
                                   {"value", 3},
                                   {"physical", nullptr},
                                   {"unit", nullptr},
                                   {"meaning", nullptr}});
  CHECK((*item(items, "model_number"))["meaning"] == "XL430-W250");
  CHECK((*item(items, "baud_rate"))["meaning"] == "57600 baud");
  const json& volts = *item(items, "present_input_voltage");
  CHECK(volts["value"] == 120);
  CHECK(volts["physical"] == 12.0);  // no float noise: 120 x 0.1 V
  CHECK(volts["unit"] == "V");
  CHECK((*item(items, "indirect_address_29"))["value"] == 634);

  auto text = run({"dxl", "--port", "sim:1", "dump", "1"});
  REQUIRE(text.code == 0);
  CHECK(text.out.find("   9  return_delay_time               250  500 us\n") != std::string::npos);
  CHECK(text.out.find("   2  model_information                 0\n") != std::string::npos);
  CHECK(text.out.find("[57600 baud]") != std::string::npos);
}

TEST_CASE("dxl scan --all-bauds finds a servo at a rate that is not --baud's default") {
  // sim: the simulated servo stays at --baud (1 Mbit/s) while the scan changes the line rate.
  auto r = run({"dxl", "--port", "sim:4", "--baud", "1000000", "--json", "scan", "--all-bauds",
                "--max-id", "5"});
  REQUIRE(r.code == 0);
  CHECK(r.j() == json::array({{{"baud", 1000000}, {"id", 4}, {"model", 1060}, {"firmware", 46}}}));
  auto text =
      run({"dxl", "--port", "sim:4", "--baud", "115200", "scan", "--all-bauds", "--max-id", "5"});
  REQUIRE(text.code == 0);
  CHECK(text.out.find("    9600 baud  -") != std::string::npos);
  CHECK(text.out.find("  115200 baud\n    ID   4") != std::string::npos);
  CHECK(text.out.find("use --baud 115200") != std::string::npos);
}

TEST_CASE("dxl scan finds nothing on an empty bus: exit code 4, at one rate and at all") {
  sim::SimBus empty;
  auto pty = swarmloc::hal::sys::open_pty_master();
  REQUIRE(pty.ok());
  sim::SimServer server(empty, *pty->master, swarmloc::hal::SystemClock::instance());
  server.start();
  auto one = run({"dxl", "--port", pty->slave_path, "--json", "scan", "--max-id", "3"});
  CHECK(one.code == swarmloc::app::kExitNotFound);
  CHECK(one.j() == json::array());
  // Every rate, each with its own open of the port.
  auto all = run({"dxl", "--port", pty->slave_path, "scan", "--all-bauds", "--max-id", "2"});
  CHECK(all.code == swarmloc::app::kExitNotFound);
  CHECK(all.out.find(" 4500000 baud  -") != std::string::npos);
  CHECK(all.out.find("no servo answered at any XL430 rate") != std::string::npos);
  server.stop();
}

TEST_CASE("dxl --trace dumps every packet on stderr, stdout unchanged") {
  auto r = run({"dxl", "--port", "sim:1", "--json", "--trace", "ping", "1"});
  REQUIRE(r.code == 0);
  CHECK(r.j()["id"] == 1);
  // The e-manual's Ping ID 1 packet, with its decoded header.
  CHECK(r.err.find(" dxl TX ID 1 ping LEN 3 | ff ff fd 00 01 03 00 01 19 4e\n") !=
        std::string::npos);
  CHECK(r.err.find(" dxl RX ID 1 status err 0x00 LEN 7 | ff ff fd 00 01 07 00 55 00 24 04 2e") !=
        std::string::npos);
  auto quiet = run({"dxl", "--port", "sim:1", "--json", "ping", "1"});
  CHECK(quiet.err.empty());
}
