// --trace below the CLI: the stream's hook sees every byte, the packet tracer turns them into
// one line per packet with the exact bytes (e-manual "Protocol 2.0" examples).
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "fixture.hpp"
#include "swarmloc/dynamixel/control_table.hpp"
#include "swarmloc/dynamixel/trace.hpp"

using namespace dxltest;
using namespace swarmloc::dxl;
using swarmloc::hal::TraceDirection;

namespace {

struct Lines {
  std::vector<std::string> lines;
  PacketTracer::Sink sink() {
    return [this](const std::string& l) { lines.push_back(l); };
  }
};

}  // namespace

TEST_CASE("trace shows a ping and its reply byte for byte, with time, direction and header") {
  SimFixture f;
  Lines out;
  trace_packets(f.stream, f.clock, f.clock.now(), out.sink());
  REQUIRE(f.bus.ping(1).ok());
  REQUIRE(out.lines.size() == 2);
  // The e-manual's "Ping ID 1" instruction packet, sent at t = 0.
  CHECK(out.lines[0] == "   0.000000 dxl TX ID 1 ping LEN 3 | ff ff fd 00 01 03 00 01 19 4e");
  // The reply: model 1060 (24 04), firmware 46 (2e), arriving after request, Return Delay
  // Time (500 us) and reply wire time at 57600 baud.
  CHECK(out.lines[1].find(" dxl RX ID 1 status err 0x00 LEN 7 | ff ff fd 00 01 07 00 55 00 24 04 "
                          "2e") != std::string::npos);
  CHECK(out.lines[1].rfind("   0.00", 0) == 0);
  CHECK(out.lines[1] != out.lines[0]);
}

TEST_CASE("trace reports bytes that form no packet as noise, before the packet behind them") {
  swarmloc::hal::ManualClock clock;
  Lines out;
  {
    PacketTracer t(clock, clock.now(), out.sink());
    // Junk, then the e-manual's ping reply (XM430-W210) split over two reads.
    const Bytes first = hex("11 22 FF FF FD 00 01 07");
    const Bytes second = hex("00 55 00 06 04 26 65 5D FF FF FD");
    t.on_bytes(TraceDirection::rx, first);
    CHECK(out.lines.empty());
    t.on_bytes(TraceDirection::rx, second);
    REQUIRE(out.lines.size() == 2);
    CHECK(out.lines[0] == "   0.000000 dxl RX noise (2 bytes, no packet) | 11 22");
    CHECK(out.lines[1] ==
          "   0.000000 dxl RX ID 1 status err 0x00 LEN 7 | ff ff fd 00 01 07 00 55 "
          "00 06 04 26 65 5d");
    clock.advance(std::chrono::milliseconds(2));
  }
  // The half header left over is shown when the tracer ends, not lost.
  REQUIRE(out.lines.size() == 3);
  CHECK(out.lines[2] == "   0.002000 dxl RX noise (3 bytes, no packet) | ff ff fd");
}

TEST_CASE("trace names servo errors and wraps long packets at 16 bytes a line") {
  swarmloc::hal::ManualClock clock;
  Lines out;
  PacketTracer t(clock, clock.now(), out.sink());
  t.on_bytes(TraceDirection::rx, encode_status(1, 0x87, {}));
  REQUIRE(out.lines.size() == 1);
  CHECK(out.lines[0].find("ID 1 status err 0x87 (Access Error) (alert) LEN 4") !=
        std::string::npos);
  std::vector<std::uint8_t> data(20, 0x01);
  t.on_bytes(TraceDirection::tx, encode_instruction(kBroadcastId, Instruction::sync_write, data));
  REQUIRE(out.lines.size() == 2);
  CHECK(out.lines[1].find("ID 254 (broadcast) sync_write LEN 23 | ff ff fd 00 fe 17 00 83") !=
        std::string::npos);
  const auto nl = out.lines[1].find('\n');
  REQUIRE(nl != std::string::npos);
  CHECK(out.lines[1].substr(nl + 1).find("| 01 01") != std::string::npos);
}

TEST_CASE("control-table items decode from a block read with sign and meaning") {
  const Bytes block = hex("FF FF FF FF");  // 4 bytes read from address 128
  CHECK(item_value(reg::present_velocity, block, 128) == -1);
  CHECK_FALSE(item_value(reg::present_position, block, 128).has_value());
  CHECK(item_value(reg::present_load, hex("00 00 18 FC"), 124) == -1000);
  CHECK(meaning(reg::baud_rate, 3) == "1000000 baud");
  CHECK(meaning(reg::baud_rate, 9) == "not an X-series baud code");
  CHECK(meaning(reg::operating_mode, 4) == "extended_position");
  CHECK(meaning(reg::shutdown, 52) == "torque off on: overheating, electrical shock, overload");
  CHECK(meaning(reg::present_position, 7).empty());
  CHECK(has_physical_unit(reg::present_input_voltage));
  CHECK_FALSE(has_physical_unit(reg::baud_rate));
}
