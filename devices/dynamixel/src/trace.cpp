#include "swarmloc/dynamixel/trace.hpp"

#include <cstdio>

#include "swarmloc/hal/hex.hpp"

namespace swarmloc::dxl {

namespace {

// Bytes per line of a dump: a 148-byte control-table reply stays readable.
constexpr std::size_t kBytesPerLine = 16;

}  // namespace

std::string describe_packet(std::span<const std::uint8_t> frame) {
  if (frame.size() < kHeaderSize + 1) return "short packet";
  const std::uint8_t id = frame[4];
  const std::size_t len = frame[5] | (static_cast<std::size_t>(frame[6]) << 8);
  std::string s = "ID " + std::to_string(id);
  if (id == kBroadcastId) s += " (broadcast)";
  const auto ins = static_cast<Instruction>(frame[7]);
  s += " " + std::string(to_string(ins));
  if (ins == Instruction::status && frame.size() > kHeaderSize + 1) {
    const std::uint8_t err = frame[8];
    s += " err " + hal::hex_byte(err);
    const auto e = static_cast<ServoError>(err & 0x7F);
    if (e != ServoError::none) s += " (" + std::string(to_string(e)) + ")";
    if (err & kAlertBit) s += " (alert)";
  }
  return s + " LEN " + std::to_string(len);
}

PacketTracer::PacketTracer(hal::Clock& clock, hal::TimePoint origin, Sink sink)
    : clock_(clock), origin_(origin), sink_(std::move(sink)) {}

PacketTracer::~PacketTracer() {
  flush();
}

void PacketTracer::emit(std::string_view dir, const std::string& what,
                        std::span<const std::uint8_t> bytes) {
  char stamp[32];
  std::snprintf(stamp, sizeof stamp, "%11.6f",
                std::chrono::duration<double>(clock_.now() - origin_).count());
  std::string line = std::string(stamp) + " dxl " + std::string(dir) + " " + what + " |";
  const std::size_t indent = line.size() - 1;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    if (i > 0 && i % kBytesPerLine == 0) line += "\n" + std::string(indent, ' ') + "|";
    line += ' ';
    line += hal::hex_digits(bytes[i]);
  }
  sink_(line);
}

void PacketTracer::take_noise() {
  const std::uint64_t garbage = parser_.stats().garbage_bytes;
  // The parser discards bytes strictly in order from the front, so the newly discarded ones
  // are exactly the next ones of rx_.
  const auto n = static_cast<std::size_t>(garbage - garbage_seen_);
  noise_.insert(noise_.end(), rx_.begin() + static_cast<std::ptrdiff_t>(cursor_),
                rx_.begin() + static_cast<std::ptrdiff_t>(cursor_ + n));
  cursor_ += n;
  garbage_seen_ = garbage;
}

void PacketTracer::on_bytes(hal::TraceDirection dir, std::span<const std::uint8_t> bytes) {
  if (dir == hal::TraceDirection::tx) {
    flush();
    // The bus master writes one whole packet per write; anything else is shown raw.
    FrameParser one;
    one.feed(bytes);
    auto f = one.next();
    if (f && f->raw.size() == bytes.size())
      emit("TX", describe_packet(bytes), bytes);
    else
      emit("TX", std::to_string(bytes.size()) + " bytes, not one packet", bytes);
    return;
  }
  rx_.insert(rx_.end(), bytes.begin(), bytes.end());
  parser_.feed(bytes);
  for (;;) {
    auto f = parser_.next();
    take_noise();
    if (!f) break;
    if (!noise_.empty()) {
      emit("RX", "noise (" + std::to_string(noise_.size()) + " bytes, no packet)", noise_);
      noise_.clear();
    }
    emit("RX", describe_packet(f->raw), f->raw);
    cursor_ += f->raw.size();
  }
  if (cursor_ > 4096) {
    rx_.erase(rx_.begin(), rx_.begin() + static_cast<std::ptrdiff_t>(cursor_));
    cursor_ = 0;
  }
}

void PacketTracer::flush() {
  noise_.insert(noise_.end(), rx_.begin() + static_cast<std::ptrdiff_t>(cursor_), rx_.end());
  if (!noise_.empty())
    emit("RX", "noise (" + std::to_string(noise_.size()) + " bytes, no packet)", noise_);
  noise_.clear();
  rx_.clear();
  cursor_ = 0;
  parser_.clear();
  garbage_seen_ = parser_.stats().garbage_bytes;
}

void trace_packets(hal::ByteStream& stream, hal::Clock& clock, hal::TimePoint origin,
                   PacketTracer::Sink sink) {
  auto tracer = std::make_shared<PacketTracer>(clock, origin, std::move(sink));
  stream.set_trace([tracer](hal::TraceDirection dir, std::span<const std::uint8_t> bytes) {
    tracer->on_bytes(dir, bytes);
  });
}

}  // namespace swarmloc::dxl
