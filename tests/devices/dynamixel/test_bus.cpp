// Bus master against the in-memory simulator on a ManualClock: every instruction, deadlines,
// retries, fault handling, group reads with per-ID results.
#include <catch2/catch.hpp>

#include "fixture.hpp"
#include "swarmloc/dynamixel/control_table.hpp"

using namespace swarmloc::dxl;
using namespace std::chrono_literals;
using dxltest::Bytes;
using dxltest::hex;
using dxltest::SimFixture;
using swarmloc::hal::Duration;
using swarmloc::hal::ErrorKind;

namespace {
Bytes le32(std::uint32_t v) {
  Bytes b;
  put_le(b, v, 4);
  return b;
}
}  // namespace

TEST_CASE("ping returns model and firmware, the reply arrives after wire time and return delay") {
  SimFixture f;
  const auto t0 = f.clock.now();
  auto p = f.bus.ping(1);
  REQUIRE(p.ok());
  CHECK(p->id == 1);
  CHECK(p->model == 1060);
  CHECK(p->firmware == 46);
  CHECK_FALSE(p->alert());
  // 10-byte request + 500 us default Return Delay Time + 14-byte reply, at 57600 baud.
  const Duration expected =
      Duration{wire_time_ns(10, 57600)} + 500us + Duration{wire_time_ns(14, 57600)};
  CHECK(f.clock.now() - t0 == expected);
  CHECK(f.stream.last_written() == hex("FF FF FD 00 01 03 00 01 19 4E"));
}

TEST_CASE("a missing servo times out exactly at the computed deadline, not a fixed one") {
  SimFixture f;
  BusOptions o = f.options;
  o.retries = 0;
  f.set_options(o);
  const auto t0 = f.clock.now();
  auto p = f.bus.ping(9);
  REQUIRE_FALSE(p.ok());
  CHECK(p.error().kind == ErrorKind::timeout);
  CHECK(p.error().message.find("ID 9") != std::string::npos);
  const Duration window = f.bus.reply_window(10, 16, 1);
  CHECK(f.clock.now() - t0 == window);
  // 10 + 16 bytes at 57600 (~4.5 ms) + 508 us + 1 ms latency + 2 ms margin: ~8 ms, not 34.
  CHECK(window < 9ms);
  CHECK(window > 7ms);
}

TEST_CASE("the reply window follows baud rate, packet size and adapter latency") {
  SimFixture f;
  BusOptions o = f.options;
  o.adapter_latency = 16ms;
  o.baud = 1'000'000;
  f.set_options(o);
  const Duration slow_adapter = f.bus.reply_window(14, 15, 1);
  o.adapter_latency = 1ms;
  f.set_options(o);
  const Duration fast_adapter = f.bus.reply_window(14, 15, 1);
  CHECK(slow_adapter - fast_adapter == 15ms);
  CHECK(f.bus.reply_window(14, 1000, 1) > f.bus.reply_window(14, 15, 1));
  o.fixed_timeout = 50ms;
  f.set_options(o);
  CHECK(f.bus.reply_window(14, 15, 1) == 50ms);
}

TEST_CASE("timeouts are retried the configured number of times") {
  SimFixture f;
  BusOptions o = f.options;
  o.retries = 2;
  f.set_options(o);
  auto r = f.bus.read(4, reg::present_position.address, 4);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == ErrorKind::timeout);
  CHECK(r.error().message.find("3 attempts") != std::string::npos);
  CHECK(f.bus.stats().transactions == 3);
  CHECK(f.bus.stats().retries == 2);
}

TEST_CASE("a dropped reply is retried and the read succeeds") {
  SimFixture f;
  f.servo(1).set_present_position_steps(1234);
  f.servo(1).inject({sim::FaultKind::drop, 1});
  auto r = f.bus.read(1, reg::present_position.address, 4);
  REQUIRE(r.ok());
  CHECK(r->signed_value() == 1234);
  CHECK(f.bus.stats().retries == 1);
  CHECK(f.bus.stats().timeouts == 1);
}

TEST_CASE("a corrupted reply is reported as crc and retried") {
  SimFixture f;
  f.servo(1).set_present_position_steps(777);
  f.servo(1).inject({sim::FaultKind::corrupt, 1});
  auto r = f.bus.read(1, reg::present_position.address, 4);
  REQUIRE(r.ok());
  CHECK(r->value() == 777);
  CHECK(f.bus.stats().corrupt_replies >= 1);

  BusOptions o = f.options;
  o.retries = 0;
  f.set_options(o);
  f.servo(1).inject({sim::FaultKind::corrupt, 1});
  auto bad = f.bus.read(1, reg::present_position.address, 4);
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().kind == ErrorKind::crc);
}

TEST_CASE("a reply with a corrupt length field is rejected at once and retried") {
  SimFixture f;
  f.servo(1).inject({sim::FaultKind::corrupt_length, 1});
  auto r = f.bus.write(1, reg::led.address, Bytes{1});
  REQUIRE(r.ok());
  CHECK(r->ok());
  CHECK(f.servo(1).peek(reg::led.address, 1) == 1);
}

TEST_CASE("garbage with a false header before the reply is skipped without a retry") {
  SimFixture f;
  f.servo(1).set_present_position_steps(2100);
  f.servo(1).inject({sim::FaultKind::garbage, 1});
  auto r = f.bus.read(1, reg::present_position.address, 4);
  REQUIRE(r.ok());
  CHECK(r->value() == 2100);
  CHECK(f.bus.stats().retries == 0);
}

TEST_CASE("a babbling port cannot stretch the deadline") {
  SimFixture f;
  BusOptions o = f.options;
  o.retries = 0;
  f.set_options(o);
  f.stream.set_babble(true);
  const auto t0 = f.clock.now();
  auto r = f.bus.read(1, reg::present_position.address, 4);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == ErrorKind::timeout);
  CHECK(f.clock.now() - t0 <= f.bus.reply_window(14, 19, 1));
  CHECK(f.stream.stats().bytes_read > 0);
}

TEST_CASE("retried read never returns the previous request's value") {
  SimFixture f;
  BusOptions o = f.options;
  o.retries = 0;
  f.set_options(o);
  auto& s = f.servo(1);
  s.set_present_position_steps(1111);
  s.poke(reg::goal_position.address, 4, 3333);
  // The reply to the first read comes just after its deadline, while the next read (same ID,
  // same size) is being prepared.
  s.inject({sim::FaultKind::late, 1, f.bus.reply_window(14, 19, 1)});
  auto first = f.bus.read(1, reg::present_position.address, 4);
  REQUIRE_FALSE(first.ok());
  auto second = f.bus.read(1, reg::goal_position.address, 4);
  REQUIRE(second.ok());
  CHECK(second->value() == 3333);
  CHECK(f.bus.stats().drained_bytes > 0);
}

TEST_CASE("a reply from another ID is ignored") {
  SimFixture f({1, 2});
  f.stream.push_bytes(encode_status(2, 0, le32(999)), f.clock.now() + 1ms);
  f.servo(1).set_present_position_steps(42);
  auto r = f.bus.read(1, reg::present_position.address, 4);
  // The stray packet arrives before our request is sent and is flushed, or ignored after.
  REQUIRE(r.ok());
  CHECK(r->value() == 42);
}

TEST_CASE("read, write and the servo's refusals") {
  SimFixture f;
  auto w = f.bus.write(1, reg::goal_position.address, le32(1500));
  REQUIRE(w.ok());
  CHECK(w->ok());
  CHECK(f.stream.last_written() ==
        encode_instruction(1, Instruction::write, hex("74 00 DC 05 00 00")));
  auto r = f.bus.read(1, reg::goal_position.address, 4);
  REQUIRE(r.ok());
  CHECK(r->value() == 1500);

  // Read-only item: Access Error, reported as a reply, not a transport failure.
  auto ro = f.bus.write(1, reg::present_position.address, le32(5));
  REQUIRE(ro.ok());
  CHECK(ro->servo_error() == ServoError::access);
  CHECK_FALSE(ro->check().ok());
  CHECK(ro->check().error().message.find("Access Error") != std::string::npos);
  // Too short for the item.
  auto shortw = f.bus.write(1, reg::goal_position.address, Bytes{1, 2});
  REQUIRE(shortw.ok());
  CHECK(shortw->servo_error() == ServoError::data_length);
  // Out of range.
  auto range = f.bus.write(1, reg::status_return_level.address, Bytes{9});
  REQUIRE(range.ok());
  CHECK(range->servo_error() == ServoError::data_range);
  // Outside the table.
  auto outside = f.bus.read(1, 700, 4);
  REQUIRE(outside.ok());
  CHECK(outside->servo_error() == ServoError::access);
}

TEST_CASE("the servo answers Access Error to an EEPROM write while torque is on") {
  SimFixture f;
  REQUIRE(f.bus.write(1, reg::torque_enable.address, Bytes{1})->ok());
  auto w = f.bus.write(1, reg::return_delay_time.address, Bytes{0});
  REQUIRE(w.ok());
  CHECK(w->servo_error() == ServoError::access);
  CHECK(f.servo(1).peek(reg::return_delay_time.address, 1) == 250);
  REQUIRE(f.bus.write(1, reg::torque_enable.address, Bytes{0})->ok());
  CHECK(f.bus.write(1, reg::return_delay_time.address, Bytes{0})->ok());
  CHECK(f.servo(1).peek(reg::return_delay_time.address, 1) == 0);
}

TEST_CASE("reg write takes effect only on action, action without reg write is refused") {
  SimFixture f;
  auto rw = f.bus.reg_write(1, reg::led.address, Bytes{1});
  REQUIRE(rw.ok());
  CHECK(rw->ok());
  CHECK(f.servo(1).peek(reg::led.address, 1) == 0);
  CHECK(f.servo(1).peek(reg::registered_instruction.address, 1) == 1);
  REQUIRE(f.bus.action(1).ok());
  CHECK(f.servo(1).peek(reg::led.address, 1) == 1);
  auto again = f.bus.action(1);
  REQUIRE(again.ok());
  CHECK(again->servo_error() == ServoError::instruction);
}

TEST_CASE("broadcast reg write and action move every servo, unanswered") {
  SimFixture f({1, 2});
  auto rw = f.bus.reg_write(kBroadcastId, reg::led.address, Bytes{1});
  REQUIRE(rw.ok());
  CHECK_FALSE(rw->confirmed);
  auto a = f.bus.action(kBroadcastId);
  REQUIRE(a.ok());
  CHECK(f.servo(1).peek(reg::led.address, 1) == 1);
  CHECK(f.servo(2).peek(reg::led.address, 1) == 1);
}

TEST_CASE("reboot clears a hardware error, the alert bit is reported beside the data") {
  SimFixture f;
  f.servo(1).set_present_position_steps(1800);
  REQUIRE(f.bus.write(1, reg::torque_enable.address, Bytes{1})->ok());
  f.servo(1).inject_hardware_error(hw_error::overload);
  CHECK_FALSE(f.servo(1).torque_on());
  auto r = f.bus.read(1, reg::present_position.address, 4);
  REQUIRE(r.ok());
  CHECK(r->ok());
  CHECK(r->alert());
  CHECK(r->value() == 1800);
  auto hw = f.bus.read(1, reg::hardware_error_status.address, 1);
  REQUIRE(hw.ok());
  CHECK(hw->value() == hw_error::overload);
  // Torque cannot come back before a reboot.
  auto t = f.bus.write(1, reg::torque_enable.address, Bytes{1});
  REQUIRE(t.ok());
  CHECK(t->servo_error() == ServoError::result_fail);
  REQUIRE(f.bus.reboot(1).ok());
  f.clock.advance(100ms);  // boot
  auto after = f.bus.read(1, reg::hardware_error_status.address, 1);
  REQUIRE(after.ok());
  CHECK(after->value() == 0);
  CHECK_FALSE(after->alert());
}

TEST_CASE("factory reset restores defaults, keeping the ID when asked") {
  SimFixture f({5});
  REQUIRE(f.bus.write(5, reg::return_delay_time.address, Bytes{0})->ok());
  REQUIRE(f.bus.factory_reset(5, ResetMode::keep_id).ok());
  f.clock.advance(100ms);
  auto r = f.bus.read(5, reg::return_delay_time.address, 1);
  REQUIRE(r.ok());
  CHECK(r->value() == 250);
  CHECK(f.stream.last_written() == encode_instruction(5, Instruction::read, hex("09 00 01 00")));
  auto refused = f.bus.factory_reset(kBroadcastId, ResetMode::all);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().kind == ErrorKind::invalid_argument);
}

TEST_CASE("clear resets the multi-turn count while stopped") {
  SimFixture f;
  f.servo(1).set_present_position_steps(3 * 4096 + 100);
  auto c = f.bus.clear_multi_turn(1);
  REQUIRE(c.ok());
  CHECK(c->ok());
  CHECK(f.servo(1).present_position_steps() == 100);
}

TEST_CASE("scan finds every servo with one broadcast ping, in ID order") {
  SimFixture f({7, 1, 3});
  const auto t0 = f.clock.now();
  auto s = f.bus.scan();
  REQUIRE(s.ok());
  REQUIRE(s->size() == 3);
  CHECK((*s)[0].id == 1);
  CHECK((*s)[1].id == 3);
  CHECK((*s)[2].id == 7);
  CHECK((*s)[2].model == 1060);
  CHECK(f.stream.last_written() == hex("FF FF FD 00 FE 03 00 01 31 42"));
  CHECK(f.clock.now() - t0 < 800ms);  // all 253 slots at 57600 baud
  auto quick = f.bus.scan(10);
  REQUIRE(quick.ok());
  CHECK(quick->size() == 3);
}

TEST_CASE("sync read reports one result per ID, a missing servo fails only its own entry") {
  SimFixture f({1, 2, 4});
  f.servo(1).set_present_position_steps(100);
  f.servo(2).set_present_position_steps(200);
  f.servo(4).set_present_position_steps(400);
  const std::uint8_t ids[] = {1, 2, 3, 4};
  auto r = f.bus.sync_read(reg::present_position.address, 4, ids);
  REQUIRE(r.ok());
  REQUIRE(r->size() == 4);
  CHECK((*r)[0].reply->value() == 100);
  CHECK((*r)[1].reply->value() == 200);
  REQUIRE_FALSE((*r)[2].reply.ok());
  CHECK((*r)[2].id == 3);
  CHECK((*r)[2].reply.error().kind == ErrorKind::timeout);
  CHECK((*r)[3].reply->value() == 400);
}

TEST_CASE("sync read retries only the IDs whose reply was lost") {
  SimFixture f({1, 2});
  f.servo(2).inject({sim::FaultKind::drop, 1});
  const std::uint8_t ids[] = {1, 2};
  auto r = f.bus.sync_read(reg::present_position.address, 4, ids);
  REQUIRE(r.ok());
  CHECK((*r)[0].reply.ok());
  CHECK((*r)[1].reply.ok());
  CHECK(f.stream.last_written() ==
        encode_instruction(kBroadcastId, Instruction::sync_read, hex("84 00 04 00 02")));
}

TEST_CASE("fast sync read parses the combined reply slot by slot") {
  SimFixture f({3, 4, 7});
  f.servo(3).set_present_position_steps(166);
  f.servo(7).set_present_position_steps(2079);
  f.servo(4).set_present_position_steps(1023);
  const std::uint8_t ids[] = {3, 7, 4};
  auto r = f.bus.fast_sync_read(reg::present_position.address, 4, ids);
  REQUIRE(r.ok());
  CHECK(f.stream.last_written() == hex("FF FF FD 00 FE 0A 00 8A 84 00 04 00 03 07 04 20 F2"));
  REQUIRE(r->size() == 3);
  CHECK((*r)[0].reply->value() == 166);
  CHECK((*r)[1].reply->value() == 2079);
  CHECK((*r)[2].reply->value() == 1023);
}

TEST_CASE("fast sync read decodes the e-manual's reply bytes exactly") {
  SimFixture f(std::vector<std::uint8_t>{});
  // Reply of the doc example (166, 2079, 1023), with running CRCs between slots.
  const Bytes reply =
      hex("FF FF FD 00 FE 19 00 55 00 03 A6 00 00 00 84 08 00 07 1F 08 00 00 16 CA 00 04 FF 03 00 "
          "00 D1 9E");
  f.stream.push_bytes(reply, f.clock.now() + 10ms);  // after the request is sent
  const std::uint8_t ids[] = {3, 7, 4};
  BusOptions o = f.options;
  o.retries = 0;
  o.fixed_timeout = 20ms;
  f.set_options(o);
  auto r = f.bus.fast_sync_read(reg::present_position.address, 4, ids);
  REQUIRE(r.ok());
  REQUIRE((*r)[0].reply.ok());
  CHECK((*r)[0].reply->value() == 166);
  CHECK((*r)[1].reply->value() == 2079);
  CHECK((*r)[2].reply->value() == 1023);
}

TEST_CASE("fast sync read with a missing servo still returns the others") {
  SimFixture f({3, 7});
  f.servo(7).set_present_position_steps(55);
  const std::uint8_t ids[] = {3, 5, 7};
  auto r = f.bus.fast_sync_read(reg::present_position.address, 4, ids);
  REQUIRE(r.ok());
  CHECK((*r)[0].reply.ok());
  CHECK_FALSE((*r)[1].reply.ok());
  CHECK((*r)[2].reply->value() == 55);
}

TEST_CASE("bulk read reads different items from different servos") {
  SimFixture f({1, 2});
  f.servo(1).set_present_input_voltage(118);
  f.servo(2).set_present_temperature(41);
  const BulkReadItem items[] = {{1, reg::present_input_voltage.address, 2},
                                {2, reg::present_temperature.address, 1}};
  auto r = f.bus.bulk_read(items);
  REQUIRE(r.ok());
  CHECK(f.stream.last_written() ==
        hex("FF FF FD 00 FE 0D 00 92 01 90 00 02 00 02 92 00 01 00 1A 05"));
  CHECK((*r)[0].reply->value() == 118);
  CHECK((*r)[1].reply->value() == 41);
  const BulkReadItem dup[] = {{1, 144, 2}, {1, 146, 1}};
  CHECK_FALSE(f.bus.bulk_read(dup).ok());
}

TEST_CASE("sync write and bulk write reach every servo, byte-exact") {
  SimFixture f({1, 2});
  const SyncWriteItem sw[] = {{1, le32(150)}, {2, le32(170)}};
  REQUIRE(f.bus.sync_write(reg::goal_position.address, 4, sw).ok());
  CHECK(f.stream.last_written() ==
        hex("FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87"));
  CHECK(f.servo(1).peek(reg::goal_position.address, 4) == 150);
  CHECK(f.servo(2).peek(reg::goal_position.address, 4) == 170);

  const BulkWriteItem bw[] = {{1, reg::max_voltage_limit.address, {0xA0, 0x00}},
                              {2, reg::temperature_limit.address, {0x50}}};
  REQUIRE(f.bus.bulk_write(bw).ok());
  CHECK(f.stream.last_written() ==
        hex("FF FF FD 00 FE 10 00 93 01 20 00 02 00 A0 00 02 1F 00 01 00 50 B7 68"));
  // 160 is outside 60..140: the servo refuses silently; 80 is fine.
  CHECK(f.servo(1).peek(reg::max_voltage_limit.address, 2) == 140);
  CHECK(f.servo(2).peek(reg::temperature_limit.address, 1) == 80);

  const SyncWriteItem wrong[] = {{1, Bytes{1, 2}}};
  auto bad = f.bus.sync_write(reg::goal_position.address, 4, wrong);
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().message.find("ID 1") != std::string::npos);
}

TEST_CASE("Status Return Level 1: writes are not answered but reads are") {
  SimFixture f;
  // The servo applies the new level before it answers, so this write is not answered.
  REQUIRE(f.bus.write(1, reg::status_return_level.address, Bytes{1}).ok() == false);
  CHECK(f.servo(1).peek(reg::status_return_level.address, 1) == 1);
  BusOptions o = f.options;
  o.status_return_level = 1;
  f.set_options(o);
  const auto timeouts_before = f.bus.stats().timeouts;
  auto w = f.bus.write(1, reg::led.address, Bytes{1});
  REQUIRE(w.ok());
  CHECK_FALSE(w->confirmed);
  CHECK(f.servo(1).peek(reg::led.address, 1) == 1);
  auto r = f.bus.read(1, reg::led.address, 1);
  REQUIRE(r.ok());
  CHECK(r->value() == 1);
  CHECK(f.bus.stats().timeouts == timeouts_before);
}

TEST_CASE("a servo at another baud rate stays silent") {
  SimFixture f;
  f.stream.set_baud(1'000'000);
  BusOptions o = f.options;
  o.baud = 1'000'000;
  o.retries = 0;
  f.set_options(o);
  auto p = f.bus.ping(1);
  REQUIRE_FALSE(p.ok());
  CHECK(p.error().kind == ErrorKind::timeout);
}

TEST_CASE("bad arguments are refused before anything is sent") {
  SimFixture f;
  CHECK(f.bus.ping(253).error().kind == ErrorKind::invalid_argument);
  CHECK(f.bus.read(kBroadcastId, 132, 4).error().kind == ErrorKind::invalid_argument);
  CHECK(f.bus.read(1, 132, 0).error().kind == ErrorKind::invalid_argument);
  const std::uint8_t dup[] = {1, 1};
  CHECK(f.bus.sync_read(132, 4, dup).error().message.find("twice") != std::string::npos);
  CHECK(f.bus.stats().transactions == 0);
}

TEST_CASE("input is flushed before a request after a failed transaction") {
  SimFixture f;
  BusOptions o = f.options;
  o.retries = 0;
  f.set_options(o);
  REQUIRE_FALSE(f.bus.ping(9).ok());
  // A stale answer from ID 1 that arrived after the failure must not answer the next ping.
  f.stream.push_bytes(encode_status(1, 0, hex("24 04 01")), f.clock.now());
  auto p = f.bus.ping(1);
  REQUIRE(p.ok());
  CHECK(p->firmware == 46);  // the simulator's, not the stale packet's 1
  CHECK(f.bus.stats().drained_bytes + f.stream.stats().flushed_bytes > 0);
}

TEST_CASE("after a clean transaction unsolicited noise is parsed over, not mistaken") {
  SimFixture f;
  REQUIRE(f.bus.ping(1).ok());
  f.stream.push_bytes(hex("00 FF FF FD 00 01 30 00 55 13"), f.clock.now());
  f.servo(1).set_present_position_steps(321);
  auto r = f.bus.read(1, reg::present_position.address, 4);
  REQUIRE(r.ok());
  CHECK(r->value() == 321);
}
