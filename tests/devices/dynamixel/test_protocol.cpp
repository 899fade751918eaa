// Protocol 2.0 codec: the e-manual's example packets byte for byte, CRC, stuffing, parser.
#include <catch2/catch.hpp>
#include <random>

#include "fixture.hpp"
#include "swarmloc/dynamixel/protocol.hpp"

using namespace swarmloc::dxl;
using dxltest::Bytes;
using dxltest::hex;

namespace {
Bytes encode(std::uint8_t id, Instruction ins, const std::string& params = "") {
  const Bytes p = hex(params);
  return encode_instruction(id, ins, p);
}
}  // namespace

TEST_CASE("crc16 is CRC-16/UMTS with the standard check value") {
  const std::string s = "123456789";
  const Bytes b(s.begin(), s.end());
  CHECK(crc16(b) == 0xFEE8);
  CHECK(crc16({}) == 0);
}

TEST_CASE("instruction packets match the e-manual examples byte for byte") {
  CHECK(encode(1, Instruction::ping) == hex("FF FF FD 00 01 03 00 01 19 4E"));
  CHECK(encode(kBroadcastId, Instruction::ping) == hex("FF FF FD 00 FE 03 00 01 31 42"));
  CHECK(encode(1, Instruction::read, "84 00 04 00") ==
        hex("FF FF FD 00 01 07 00 02 84 00 04 00 1D 15"));
  CHECK(encode(1, Instruction::write, "74 00 00 02 00 00") ==
        hex("FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89"));
  CHECK(encode(1, Instruction::reg_write, "68 00 C8 00 00 00") ==
        hex("FF FF FD 00 01 09 00 04 68 00 C8 00 00 00 AE 8E"));
  CHECK(encode(1, Instruction::action) == hex("FF FF FD 00 01 03 00 05 02 CE"));
  CHECK(encode(1, Instruction::factory_reset, "01") == hex("FF FF FD 00 01 04 00 06 01 A1 E6"));
  CHECK(encode(1, Instruction::reboot) == hex("FF FF FD 00 01 03 00 08 2F 4E"));
  CHECK(encode(1, Instruction::clear, "01 44 58 4C 22") ==
        hex("FF FF FD 00 01 08 00 10 01 44 58 4C 22 B1 DC"));
  CHECK(encode(kBroadcastId, Instruction::sync_read, "84 00 04 00 01 02") ==
        hex("FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA"));
  CHECK(
      encode(kBroadcastId, Instruction::sync_write, "74 00 04 00 01 96 00 00 00 02 AA 00 00 00") ==
      hex("FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87"));
  CHECK(encode(kBroadcastId, Instruction::bulk_read, "01 90 00 02 00 02 92 00 01 00") ==
        hex("FF FF FD 00 FE 0D 00 92 01 90 00 02 00 02 92 00 01 00 1A 05"));
  CHECK(encode(kBroadcastId, Instruction::bulk_write, "01 20 00 02 00 A0 00 02 1F 00 01 00 50") ==
        hex("FF FF FD 00 FE 10 00 93 01 20 00 02 00 A0 00 02 1F 00 01 00 50 B7 68"));
  CHECK(encode(kBroadcastId, Instruction::fast_sync_read, "84 00 04 00 03 07 04") ==
        hex("FF FF FD 00 FE 0A 00 8A 84 00 04 00 03 07 04 20 F2"));
  CHECK(encode(1, Instruction::control_table_backup, "01 43 54 52 4C") ==
        hex("FF FF FD 00 01 08 00 20 01 43 54 52 4C 16 F5"));
}

TEST_CASE("status packets match the e-manual examples byte for byte") {
  const Bytes ping_params = hex("06 04 26");
  CHECK(encode_status(1, 0, ping_params) == hex("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D"));
  const Bytes value = hex("A6 00 00 00");
  CHECK(encode_status(1, 0, value) == hex("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0"));
  CHECK(encode_status(1, 0, {}) == hex("FF FF FD 00 01 04 00 55 00 A1 0C"));
}

TEST_CASE("stuffing inserts FD after FF FF FD in the payload and LEN counts it") {
  const Bytes packet = encode(1, Instruction::write, "E0 00 FF FF FD 01");
  CHECK(packet == hex("FF FF FD 00 01 0A 00 03 E0 00 FF FF FD FD 01 67 7A"));
  FrameParser p;
  p.feed(packet);
  auto f = p.next();
  REQUIRE(f);
  CHECK(unstuff(f->body) == hex("E0 00 FF FF FD 01"));
}

TEST_CASE("stuffing round-trips random payloads rich in FF and FD") {
  std::mt19937 rng(42);
  std::uniform_int_distribution<int> pick(0, 3);
  const std::uint8_t alphabet[] = {0xFF, 0xFD, 0x00, 0x55};
  for (int trial = 0; trial < 500; ++trial) {
    Bytes payload(static_cast<std::size_t>(trial % 40 + 1));
    for (auto& b : payload) b = alphabet[pick(rng)];
    Bytes stuffed;
    append_stuffed(stuffed, payload);
    // No unstuffed FF FF FD may remain that a receiver could take for a header.
    for (std::size_t i = 0; i + 3 < stuffed.size(); ++i)
      if (stuffed[i] == 0xFF && stuffed[i + 1] == 0xFF && stuffed[i + 2] == 0xFD) {
        REQUIRE(stuffed[i + 3] == 0xFD);
        i += 3;
      }
    REQUIRE(unstuff(stuffed) == payload);
    // And through a whole status packet and the parser.
    const Bytes pkt = encode_status(7, 0, payload);
    FrameParser parser;
    parser.feed(pkt);
    auto f = parser.next();
    REQUIRE(f);
    auto st = decode_status(*f);
    REQUIRE(st.ok());
    REQUIRE(st->params == payload);
  }
}

TEST_CASE("parser resynchronises after garbage, a truncated packet and a CRC failure") {
  FrameParser p;
  const Bytes good = hex("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0");
  Bytes stream = hex("00 13 FF 42 FF FF 10");       // garbage with lone FFs
  Bytes truncated(good.begin(), good.begin() + 9);  // a reply cut short
  stream.insert(stream.end(), truncated.begin(), truncated.end());
  Bytes bad_crc = good;
  bad_crc[10] ^= 0x01;
  stream.insert(stream.end(), bad_crc.begin(), bad_crc.end());
  stream.insert(stream.end(), good.begin(), good.end());
  p.set_max_length(20);
  p.feed(stream);
  auto f = p.next();
  REQUIRE(f);
  CHECK(std::equal(f->raw.begin(), f->raw.end(), good.begin(), good.end()));
  CHECK_FALSE(p.next());
  CHECK(p.stats().crc_errors >= 1);
  CHECK(p.stats().garbage_bytes > 0);
}

TEST_CASE("parser finds a packet that arrives one byte at a time, and two packets in one feed") {
  FrameParser p;
  const Bytes a = encode_status(1, 0, hex("A6 00 00 00"));
  const Bytes b = encode_status(2, 0, hex("1F 08 00 00"));
  for (std::size_t i = 0; i + 1 < a.size(); ++i) {
    p.feed({&a[i], 1});
    REQUIRE_FALSE(p.next());
  }
  Bytes rest{a.back()};
  rest.insert(rest.end(), b.begin(), b.end());
  p.feed(rest);
  auto f1 = p.next();
  REQUIRE(f1);
  CHECK(f1->id == 1);
  auto f2 = p.next();
  REQUIRE(f2);
  CHECK(f2->id == 2);
  CHECK_FALSE(p.next());
}

TEST_CASE(
    "a corrupt length field is rejected before any body is read and the next packet is found") {
  // DynamixelSDK reads LEN+7 bytes into an 11-byte stack buffer before checking the CRC.
  Bytes stream = encode_status(1, 0, {});
  stream[5] = 40;  // LEN 40 on an 11-byte packet
  const Bytes good = encode_status(1, 0, {});
  stream.insert(stream.end(), good.begin(), good.end());
  FrameParser p(5);  // the largest LEN an empty status can have
  p.feed(stream);
  auto f = p.next();
  REQUIRE(f);
  CHECK(std::equal(f->raw.begin(), f->raw.end(), good.begin(), good.end()));
  CHECK_FALSE(p.next());
  CHECK(p.stats().bad_headers == 1);
}

TEST_CASE("a header-sized LEN above the maximum is never waited for") {
  FrameParser p(5);
  p.feed(hex("FF FF FD 00 01 FF 03"));  // LEN 1023: would need a kilobyte
  CHECK_FALSE(p.next());
  CHECK(p.stats().bad_headers == 1);
  CHECK(p.buffered() < 7);
}

TEST_CASE("FF FF FD FD is stuffed data, never a header") {
  FrameParser p;
  p.feed(hex("FF FF FD FD 01 03 00 01 19 4E"));
  CHECK_FALSE(p.next());
  CHECK(p.stats().frames == 0);
}

TEST_CASE("status decoding splits the error byte and keeps the alert bit apart") {
  FrameParser p;
  p.feed(encode_status(3, 0x80 | 7, {}));
  auto f = p.next();
  REQUIRE(f);
  auto st = decode_status(*f);
  REQUIRE(st.ok());
  CHECK(st->alert());
  CHECK(st->servo_error() == ServoError::access);
  const std::string text = describe_error_byte(st->error);
  CHECK(text.find("Access Error (7)") != std::string::npos);
  CHECK(text.find("hardware error") != std::string::npos);
  CHECK(describe_error_byte(0x80).find("Access") == std::string::npos);
}

TEST_CASE("a non-status frame is not decoded as a status") {
  FrameParser p;
  p.feed(encode(1, Instruction::ping));
  auto f = p.next();
  REQUIRE(f);
  CHECK_FALSE(decode_status(*f).ok());
}

TEST_CASE("little-endian helpers sign-extend by size") {
  CHECK(get_le_signed(hex("FF FF")) == -1);
  CHECK(get_le_signed(hex("18 FC")) == -1000);
  CHECK(get_le_signed(hex("FF FF FF FF")) == -1);
  CHECK(get_le_signed(hex("FF")) == -1);
  CHECK(get_le(hex("A6 00 00 00")) == 166);
  Bytes out;
  put_le(out, static_cast<std::uint32_t>(-2), 4);
  CHECK(out == hex("FE FF FF FF"));
}

TEST_CASE("baud codes follow the X-series table") {
  CHECK(baud_from_code(1) == 57600u);
  CHECK(baud_from_code(3) == 1000000u);
  CHECK(baud_from_code(7) == 4500000u);
  CHECK_FALSE(baud_from_code(8));
  CHECK(code_from_baud(4000000) == 6);
  CHECK_FALSE(code_from_baud(12345));
  // 10 bits per byte on the wire.
  CHECK(wire_time_ns(10, 1'000'000) == 100'000);
}
