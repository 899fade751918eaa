// Protocol 2.0 packet trace: decodes what a ByteStream's trace hook sees into packets, one
// line each with a timestamp, the direction, the decoded header and the exact bytes:
//
//    0.000812 dxl TX ID 1 ping LEN 3 | ff ff fd 00 01 03 00 01 19 4e
//    0.001391 dxl RX ID 1 status err 0x00 LEN 7 | ff ff fd 00 01 07 00 55 00 24 04 2e ...
//    0.034000 dxl RX noise (5 bytes, no packet) | 11 12 13 14 15
//
// Received bytes that never form a valid packet (another baud rate, a second master, a corrupt
// reply) are shown as noise, so a wrong baud rate is visible at a glance.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "swarmloc/dynamixel/protocol.hpp"
#include "swarmloc/hal/byte_stream.hpp"
#include "swarmloc/hal/clock.hpp"

namespace swarmloc::dxl {

// "ID 1 ping LEN 3", "ID 254 (broadcast) sync_read LEN 9", "ID 1 status err 0x07 (Access
// Error) LEN 4" for one whole frame, header to CRC; the frame is not checked.
[[nodiscard]] std::string describe_packet(std::span<const std::uint8_t> frame);

class PacketTracer {
 public:
  using Sink = std::function<void(const std::string& line)>;
  // Lines are stamped with `clock` in seconds since `origin`.
  PacketTracer(hal::Clock& clock, hal::TimePoint origin, Sink sink);
  ~PacketTracer();
  PacketTracer(const PacketTracer&) = delete;
  PacketTracer& operator=(const PacketTracer&) = delete;

  // The ByteStream trace hook.
  void on_bytes(hal::TraceDirection dir, std::span<const std::uint8_t> bytes);
  // Reports received bytes that have not formed a packet yet as noise (called before every
  // transmission and on destruction: a half packet never waits silently for the next one).
  void flush();

 private:
  void take_noise();
  void emit(std::string_view dir, const std::string& what, std::span<const std::uint8_t> bytes);

  hal::Clock& clock_;
  hal::TimePoint origin_;
  Sink sink_;
  FrameParser parser_;
  std::vector<std::uint8_t> rx_;     // received bytes not yet reported, from `cursor_` on
  std::size_t cursor_ = 0;           // first byte of rx_ the parser has not discarded or framed
  std::uint64_t garbage_seen_ = 0;   // parser garbage count already moved to noise_
  std::vector<std::uint8_t> noise_;  // discarded bytes not yet reported
};

// Turns tracing on for `stream`: every packet goes to `sink` as a line. The tracer lives as
// long as the stream's hook (until set_trace({}) or the stream's end).
void trace_packets(hal::ByteStream& stream, hal::Clock& clock, hal::TimePoint origin,
                   PacketTracer::Sink sink);

}  // namespace swarmloc::dxl
