// Xl430 driver over the in-memory simulator: named registers, EEPROM lock, modes, motion.
#include <catch2/catch.hpp>

#include "fixture.hpp"
#include "swarmloc/dynamixel/xl430.hpp"

using namespace swarmloc::dxl;
using namespace std::chrono_literals;
using dxltest::SimFixture;
using swarmloc::hal::ErrorKind;

TEST_CASE("the control table has every XL430 item with size and access") {
  const auto t = xl430_control_table();
  CHECK(t.size() == 21 + 30 + 112);  // EEPROM + RAM items + 56 indirect address/data pairs
  const Register* pp = find_register("present_position");
  REQUIRE(pp);
  CHECK(pp->address == 132);
  CHECK(pp->size == 4);
  CHECK_FALSE(pp->writable());
  CHECK(find_register("torque_enable")->area() == Area::ram);
  CHECK(find_register("return_delay_time")->area() == Area::eeprom);
  CHECK(find_register("indirect_data_56")->address == 661);
  CHECK(find_register("indirect_address_29")->address == 578);
  CHECK(find_register_at(116) == find_register("goal_position"));
  CHECK(find_register("no_such_item") == nullptr);
  // Items never overlap.
  for (std::size_t i = 1; i < t.size(); ++i) REQUIRE(t[i - 1].end() <= t[i].address);
}

TEST_CASE("probe checks the model number") {
  SimFixture f;
  Xl430 x(f.bus, 1);
  REQUIRE(x.probe().ok());
  f.servo(1).poke(0, 2, 1030);  // an XM430-W210
  auto p = x.probe();
  REQUIRE_FALSE(p.ok());
  CHECK(p.error().kind == ErrorKind::unsupported);
}

TEST_CASE("get and set by name, with range and access checks naming the item") {
  SimFixture f;
  Xl430 x(f.bus, 1);
  REQUIRE(x.set("led", 1).ok());
  CHECK(*x.get("led") == 1);
  auto unknown = x.get("speed");
  REQUIRE_FALSE(unknown.ok());
  CHECK(unknown.error().kind == ErrorKind::not_found);
  auto ro = x.set("present_position", 5);
  REQUIRE_FALSE(ro.ok());
  CHECK(ro.error().message.find("read-only") != std::string::npos);
  auto range = x.set("status_return_level", 3);
  REQUIRE_FALSE(range.ok());
  CHECK(range.error().message.find("status_return_level") != std::string::npos);
  CHECK_FALSE(x.set("operating_mode", 2).ok());
  CHECK(f.bus.stats().transactions == 2);  // the refusals sent nothing
  f.servo(1).set_present_load(-250);
  CHECK(*x.get("present_load") == -250);
}

TEST_CASE("EEPROM writes are refused while torque is on, with a clear message") {
  SimFixture f;
  Xl430 x(f.bus, 1);
  REQUIRE(x.set_torque(true).ok());
  auto e = x.set("id", 5);
  REQUIRE_FALSE(e.ok());
  CHECK(e.error().message.find("torque is on") != std::string::npos);
  CHECK(e.error().message.find("EEPROM") != std::string::npos);
  CHECK(f.servo(1).id() == 1);
  REQUIRE(x.set_torque(false).ok());
  REQUIRE(x.set("return_delay_time", 0).ok());
  CHECK(f.servo(1).peek(reg::return_delay_time.address, 1) == 0);
}

TEST_CASE("changing the ID moves the servo to its new address") {
  SimFixture f;
  Xl430 x(f.bus, 1);
  REQUIRE(x.set("id", 9).ok());
  CHECK(f.bus.ping(9).ok());
  CHECK(f.sim.servo(1) == nullptr);
}

TEST_CASE("operating mode: set, read back, and the servo resets the profile") {
  SimFixture f;
  Xl430 x(f.bus, 1);
  REQUIRE(x.set_profile(100, 20).ok());
  REQUIRE(x.set_operating_mode(OperatingMode::extended_position).ok());
  CHECK(*x.operating_mode() == OperatingMode::extended_position);
  CHECK(*x.get("profile_velocity") == 0);
  CHECK(*x.get("profile_acceleration") == 0);
}

TEST_CASE("position mode refuses goals outside 0..4095, extended mode takes multi-turn goals") {
  SimFixture f;
  Xl430 x(f.bus, 1);
  auto bad = x.set_goal_position_steps(5000);
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().message.find("extended_position") != std::string::npos);
  REQUIRE(x.set_operating_mode(OperatingMode::extended_position).ok());
  REQUIRE(x.set_goal_position_steps(5000).ok());
  CHECK(*x.goal_position_steps() == 5000);
}

TEST_CASE("the servo follows a goal angle with its profile velocity") {
  SimFixture f;
  Xl430 x(f.bus, 1, AngleMap(2037));
  f.servo(1).set_present_position_steps(2037);
  REQUIRE(x.set_profile(50, 0).ok());  // 50 x 0.229 rpm = 781 steps/s
  REQUIRE(x.set_torque(true).ok());
  REQUIRE(x.set_goal_angle(std::numbers::pi / 2).ok());
  CHECK(*x.goal_position_steps() == 2037 + 1024);
  f.clock.advance(500ms);
  const auto mid = *x.present_position_steps();
  CHECK(mid == Approx(2037 + 0.5 * 50 * 0.229 / 60 * 4096).margin(25));
  f.clock.advance(2s);
  CHECK(*x.present_angle() == Approx(std::numbers::pi / 2).margin(2 * kRadPerStep));
  auto fb = x.feedback();
  REQUIRE(fb.ok());
  CHECK(fb->position == 2037 + 1024);
  CHECK(fb->input_voltage == 120);
}

TEST_CASE("step() drives the dynamics without a bus, for the world simulator") {
  sim::SimXl430 s(1);
  s.poke(reg::torque_enable.address, 1, 1);
  s.poke(reg::goal_position.address, 4, 3000);
  s.step(3s);
  CHECK(s.present_position_steps() == 3000);
  s.set_present_load(500);
  CHECK(static_cast<std::int16_t>(s.peek(reg::present_load.address, 2)) == 500);
}

TEST_CASE("position PID gains are written together and read back") {
  SimFixture f;
  Xl430 x(f.bus, 1);
  REQUIRE(x.set_position_pid({800, 10, 3000}).ok());
  auto g = x.position_pid();
  REQUIRE(g.ok());
  CHECK(g->p == 800);
  CHECK(g->i == 10);
  CHECK(g->d == 3000);
  CHECK_FALSE(x.set_position_pid({20000, 0, 0}).ok());
}

TEST_CASE("hardware errors are decoded with readable reasons and cleared by reboot") {
  SimFixture f;
  Xl430 x(f.bus, 1);
  REQUIRE(x.set_torque(true).ok());
  f.servo(1).inject_hardware_error(hw_error::overheating | hw_error::input_voltage);
  auto hw = x.hardware_error();
  REQUIRE(hw.ok());
  CHECK(x.alert());
  CHECK(hw->has(hw_error::overheating));
  const std::string text = hw->describe();
  CHECK(text.find("overheating") != std::string::npos);
  CHECK(text.find("input voltage") != std::string::npos);
  CHECK_FALSE(*x.torque_enabled());  // overheating is in the default Shutdown mask
  CHECK(HardwareError{0}.describe() == "none");
  REQUIRE(x.clear_hardware_error(f.clock).ok());
  CHECK_FALSE(x.alert());
  CHECK_FALSE(x.hardware_error()->any());
}

TEST_CASE("input voltage alone does not shut down with the default Shutdown mask") {
  SimFixture f;
  Xl430 x(f.bus, 1);
  REQUIRE(x.set_torque(true).ok());
  f.servo(1).inject_hardware_error(hw_error::input_voltage);
  CHECK(*x.torque_enabled());
  CHECK(x.alert());
}
