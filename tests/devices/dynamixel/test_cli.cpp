// `swarmloc dxl` end to end: JSON contract, exit codes and the messages of the bring-up guide.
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
using namespace std::chrono_literals;

using Run = swarmloc::test::DxlRun;

Run run(std::vector<std::string> args) {
  return swarmloc::test::run_dxl(std::move(args));
}

// The simulator on a pty, so state persists across invocations (as with `swarmloc dxl-sim`).
struct PtySim {
  sim::SimBus bus;
  swarmloc::hal::sys::PtyPair pty;
  std::unique_ptr<sim::SimServer> server;
  explicit PtySim(bool model_baud = false) {
    for (std::uint8_t id : {1, 2}) {
      auto& s = bus.add(id);
      s.poke(reg::baud_rate.address, 1, 3);  // 1 Mbit/s
    }
    auto p = swarmloc::hal::sys::open_pty_master();
    REQUIRE(p.ok());
    pty = std::move(*p);
    server =
        std::make_unique<sim::SimServer>(bus, *pty.master, swarmloc::hal::SystemClock::instance());
    if (model_baud) server->set_line_baud(pty.slave_baud);
    server->start();
  }
  ~PtySim() { server->stop(); }
  std::vector<std::string> base() const {
    // A generous fixed timeout: the test machine may be busy; timeouts are tested elsewhere.
    return {"dxl", "--port", pty.slave_path, "--baud", "1000000", "--timeout-ms", "500", "--json"};
  }
  Run dxl(std::vector<std::string> cmd) const {
    auto a = base();
    a.insert(a.end(), cmd.begin(), cmd.end());
    return run(a);
  }
};

}  // namespace

TEST_CASE("dxl scan and ping print the JSON contract") {
  auto r = run({"dxl", "--port", "sim:1,2", "--json", "scan", "--max-id", "5"});
  REQUIRE(r.code == 0);
  const json list = r.j();
  REQUIRE(list.size() == 2);
  CHECK(list[0] == json{{"id", 1}, {"model", 1060}, {"firmware", 46}});
  CHECK(list[1]["id"] == 2);
  auto p = run({"dxl", "--port", "sim:3", "--json", "ping", "3"});
  REQUIRE(p.code == 0);
  CHECK(p.j() == json{{"id", 3}, {"model", 1060}, {"firmware", 46}});
}

TEST_CASE("dxl ping of a missing servo fails with a timeout error object") {
  auto r = run({"dxl", "--port", "sim:1", "--json", "--retries", "0", "ping", "9"});
  CHECK(r.code != 0);
  CHECK(r.j()["error"] == "timeout");
  CHECK(r.j()["message"].get<std::string>().find("ID 9") != std::string::npos);
}

TEST_CASE("dxl read and get report id, address, length, value and name") {
  auto r = run({"dxl", "--port", "sim:1", "--json", "read", "1", "132", "4"});
  REQUIRE(r.code == 0);
  CHECK(r.j() == json{{"id", 1},
                      {"address", 132},
                      {"length", 4},
                      {"value", 2048},
                      {"name", "present_position"}});
  auto g = run({"dxl", "--port", "sim:1", "--json", "get", "1", "return_delay_time"});
  REQUIRE(g.code == 0);
  CHECK(g.j()["value"] == 250);
  CHECK(g.j()["address"] == 9);
  auto text = run({"dxl", "--port", "sim:1", "get", "1", "present_input_voltage"});
  CHECK(text.out.find("12 V") != std::string::npos);
}

TEST_CASE("dxl reports servo refusals with the servo's error code") {
  auto r = run({"dxl", "--port", "sim:1", "--json", "write", "1", "132", "4", "5"});
  CHECK(r.code != 0);
  CHECK(r.j()["error"] == "servo");
  CHECK(r.j()["code"] == 7);
}

TEST_CASE("dxl usage errors are reported as usage") {
  auto r = run({"dxl", "--port", "sim:1", "--json", "get", "1", "speed"});
  CHECK(r.code == swarmloc::app::kExitUsage);
  CHECK(r.j()["error"] == "usage");
  auto range = run({"dxl", "--port", "sim:1", "--json", "set", "1", "status_return_level", "7"});
  CHECK(range.code == swarmloc::app::kExitUsage);
  auto id = run({"dxl", "--port", "sim:1", "--json", "ping", "300"});
  CHECK(id.j()["error"] == "usage");
}

TEST_CASE("dxl refuses an EEPROM write while torque is on, over a pty") {
  PtySim sim;
  REQUIRE(sim.dxl({"set", "1", "torque_enable", "1"}).code == 0);
  auto r = sim.dxl({"set", "1", "id", "5"});
  CHECK(r.code != 0);
  CHECK(r.j()["error"] == "servo");
  CHECK(r.j()["code"] == 7);
  CHECK(r.j()["message"].get<std::string>().find("torque is on") != std::string::npos);
  REQUIRE(sim.dxl({"set", "1", "torque_enable", "0"}).code == 0);
  auto ok = sim.dxl({"set", "1", "return_delay_time", "0"});
  REQUIRE(ok.code == 0);
  CHECK(sim.bus.servo(1)->peek(reg::return_delay_time.address, 1) == 0);
}

TEST_CASE("dxl sync-write then sync-read over a pty, with a per-ID error for a missing servo") {
  PtySim sim;
  REQUIRE(sim.dxl({"sync-write", "goal_position", "1=1000", "2=3000"}).code == 0);
  auto r = sim.dxl({"sync-read", "goal_position", "1", "2"});
  REQUIRE(r.code == 0);
  CHECK(r.j() == json::array({{{"id", 1}, {"value", 1000}}, {{"id", 2}, {"value", 3000}}}));
  auto partial = sim.dxl({"--retries", "0", "sync-read", "goal_position", "1", "3"});
  CHECK(partial.code != 0);
  const json list = partial.j();
  CHECK(list[0]["value"] == 1000);
  CHECK(list[1]["error"] == "timeout");
  auto fast = sim.dxl({"sync-read", "--fast", "goal_position", "2"});
  REQUIRE(fast.code == 0);
  CHECK(fast.j()[0]["value"] == 3000);
}

TEST_CASE("dxl reboot clears a hardware error and the alert is shown beside the data") {
  PtySim sim;
  sim.bus.servo(2)->set_boot_time(0ms);
  sim.bus.servo(2)->inject_hardware_error(hw_error::overload);
  auto g = sim.dxl({"get", "2", "present_position"});
  REQUIRE(g.code == 0);
  CHECK(g.j()["alert"] == true);
  auto text = run({"dxl", "--port", sim.pty.slave_path, "--baud", "1000000", "--timeout-ms", "500",
                   "get", "2", "hardware_error_status"});
  CHECK(text.out.find("overload") != std::string::npos);
  CHECK(text.err.find("alert") != std::string::npos);
  REQUIRE(sim.dxl({"reboot", "2"}).code == 0);
  CHECK(sim.dxl({"get", "2", "hardware_error_status"}).j()["value"] == 0);
}

TEST_CASE("dxl monitor and bench run against the simulator") {
  auto m =
      run({"dxl", "--port", "sim:1", "--json", "monitor", "1", "--rate-hz", "200", "--count", "3"});
  REQUIRE(m.code == 0);
  std::istringstream lines(m.out);
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    const json j = json::parse(line);
    CHECK(j["position"] == 2048);
    CHECK(j["voltage_v"].get<double>() == Approx(12.0));
    ++n;
  }
  CHECK(n == 3);
  auto b = run({"dxl", "--port", "sim:1,2", "--baud", "1000000", "--json", "bench", "1", "2",
                "--count", "20"});
  REQUIRE(b.code == 0);
  CHECK(b.j().size() == 2);
  CHECK(b.j()[0]["failures"] == 0);
  CHECK(b.j()[1]["failures"] == 0);
}

TEST_CASE("dxl opens its port exclusively") {
  PtySim sim;
  auto held =
      swarmloc::hal::sys::open_serial_port(sim.pty.slave_path, {1000000, true, std::nullopt});
  REQUIRE(held.ok());
  auto r = sim.dxl({"ping", "1"});
  CHECK(r.code == swarmloc::app::kExitNoDevice);
  CHECK(r.j()["error"] == "busy");
  CHECK(r.j()["message"].get<std::string>().find("in use") != std::string::npos);
}

TEST_CASE("dxl refuses a baud rate no XL430 has and lists the valid ones") {
  auto r = run({"dxl", "--port", "sim:1", "--baud", "12345", "ping", "1"});
  CHECK(r.code == swarmloc::app::kExitUsage);
  CHECK_THAT(r.err, Catch::Contains("--baud 12345 is not an XL430 rate (one of 9600, 57600, "
                                    "115200, 1000000, 2000000, 3000000, 4000000, 4500000)"));
}

TEST_CASE("dxl set id refuses an ID another servo answers at, unless --force") {
  auto r = run({"dxl", "--port", "sim:1,2", "set", "1", "id", "2"});
  CHECK(r.code == swarmloc::app::kExitUsage);
  CHECK_THAT(r.err, Catch::Contains("refusing to set ID 1 to 2: a servo (model 1060) already "
                                    "answers at ID 2"));
  CHECK_THAT(r.err, Catch::Contains("--force"));
  auto j = run({"dxl", "--port", "sim:1,2", "--json", "set", "1", "id", "2"});
  CHECK(j.j()["error"] == "usage");
  CHECK(run({"dxl", "--port", "sim:1,2", "set", "1", "id", "3"}).code == 0);
  CHECK(run({"dxl", "--port", "sim:1,2", "set", "1", "id", "1"}).code == 0);  // unchanged
  CHECK(run({"dxl", "--port", "sim:1,2", "set", "--force", "1", "id", "2"}).code == 0);
}

TEST_CASE("dxl set baud_rate says which --baud the next command needs") {
  auto r = run({"dxl", "--port", "sim:1", "set", "1", "baud_rate", "3"});
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("ID 1 now listens at 1000000 baud: run the next command "
                                    "with --baud 1000000"));
  auto j = run({"dxl", "--port", "sim:1", "--json", "set", "1", "baud_rate", "1"});
  REQUIRE(j.code == 0);
  CHECK(j.j()["next_baud"] == 57600);
  auto other = run({"dxl", "--port", "sim:1", "--json", "set", "1", "return_delay_time", "0"});
  CHECK_FALSE(other.j().contains("next_baud"));
}

TEST_CASE("dxl sync-write makes the checks of set") {
  auto mode = run({"dxl", "--port", "sim:1,2", "sync-write", "operating_mode", "1=3", "2=2"});
  CHECK(mode.code == swarmloc::app::kExitUsage);
  CHECK_THAT(mode.err, Catch::Contains("operating_mode = 2 is not an XL430 mode"));
  PtySim sim;
  REQUIRE(sim.dxl({"set", "2", "torque_enable", "1"}).code == 0);
  auto locked = sim.dxl({"sync-write", "return_delay_time", "1=10", "2=10"});
  CHECK(locked.code == swarmloc::app::kExitUsage);
  CHECK_THAT(locked.j()["message"].get<std::string>(),
             Catch::Contains("torque is on at ID 2, so the EEPROM is locked"));
  CHECK(sim.bus.servo(1)->peek(reg::return_delay_time.address, 1) == 250);  // nothing sent
  REQUIRE(sim.dxl({"set", "2", "torque_enable", "0"}).code == 0);
  REQUIRE(sim.dxl({"sync-write", "return_delay_time", "1=10", "2=10"}).code == 0);
  // An unanswered write needs a read to confirm it.
  auto back = sim.dxl({"sync-read", "return_delay_time", "1", "2"});
  CHECK(back.j() == json::array({{{"id", 1}, {"value", 10}}, {{"id", 2}, {"value", 10}}}));
}

TEST_CASE("the pty simulator answers only a host at the servo's baud rate") {
  PtySim sim(true);  // servos at 1 Mbit/s
  auto at = [&](const std::string& baud, std::vector<std::string> cmd) {
    std::vector<std::string> a{"dxl",          "--port", sim.pty.slave_path, "--baud", baud,
                               "--timeout-ms", "200",    "--retries",        "0",      "--json"};
    a.insert(a.end(), cmd.begin(), cmd.end());
    return run(a);
  };
  CHECK(at("1000000", {"ping", "1"}).code == 0);
  auto wrong = at("57600", {"ping", "1"});
  CHECK(wrong.code != 0);
  CHECK(wrong.j()["error"] == "timeout");
  // Move ID 1 to 57600: now it is the other way round (the reply to the set still comes at
  // the old rate).
  auto set = at("1000000", {"set", "1", "baud_rate", "1"});
  REQUIRE(set.code == 0);
  CHECK(set.j()["next_baud"] == 57600);
  CHECK(at("57600", {"ping", "1"}).code == 0);
  CHECK(at("1000000", {"ping", "1"}).code != 0);
  CHECK(at("1000000", {"ping", "2"}).code == 0);
}
