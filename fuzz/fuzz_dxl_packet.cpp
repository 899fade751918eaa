// Dynamixel Protocol 2.0 frame parser over an arbitrary byte stream.
//
// The input is split into chunks whose sizes the input itself chooses, and fed to one
// parser chunk by chunk and to a second parser one byte at a time. Invariants:
//  - both parsers find exactly the same frames (the result never depends on how the UART
//    driver happened to split the bytes);
//  - every frame starts with FF FF FD 00, its LEN fits the limit, its CRC is right, its body
//    lies inside the frame, and it was really in the input at that position;
//  - a decoded status packet re-encodes (encode_status) to a frame that parses back to the
//    same ID, error and parameters (encode(parse(x)) round trip), and unstuffing undoes
//    stuffing for any byte string.
#include <algorithm>
#include <cstring>
#include <vector>

#include "fuzz_input.hpp"
#include "swarmloc/dynamixel/protocol.hpp"

using namespace swarmloc;

namespace {

struct Seen {
  std::uint8_t id;
  std::uint8_t instruction;
  std::vector<std::uint8_t> raw;
  bool operator==(const Seen&) const = default;
};

void check_frame(const dxl::FrameView& f, std::size_t max_length) {
  SWARMLOC_FUZZ_CHECK(f.raw.size() >= dxl::kHeaderSize + 3);
  SWARMLOC_FUZZ_CHECK(f.raw[0] == 0xFF && f.raw[1] == 0xFF && f.raw[2] == 0xFD && f.raw[3] == 0x00);
  SWARMLOC_FUZZ_CHECK(f.id == f.raw[4] && f.id != 0xFD && f.id != 0xFF);
  const std::size_t len = f.raw[5] | (std::size_t{f.raw[6]} << 8);
  SWARMLOC_FUZZ_CHECK(len <= max_length && f.raw.size() == dxl::kHeaderSize + len);
  SWARMLOC_FUZZ_CHECK(f.instruction == f.raw[7]);
  SWARMLOC_FUZZ_CHECK(f.body.data() == f.raw.data() + 8 && f.body.size() == len - 3);
  const std::uint16_t crc =
      static_cast<std::uint16_t>(f.raw[f.raw.size() - 2] | (f.raw[f.raw.size() - 1] << 8));
  SWARMLOC_FUZZ_CHECK(dxl::crc16(f.raw.first(f.raw.size() - 2)) == crc);
}

void check_status_round_trip(const dxl::FrameView& f) {
  auto status = dxl::decode_status(f);
  if (f.instruction != static_cast<std::uint8_t>(dxl::Instruction::status)) {
    SWARMLOC_FUZZ_CHECK(!status);
    return;
  }
  if (!status) return;  // a status frame without an error byte is refused, not misread
  const auto again = dxl::encode_status(status->id, status->error, status->params);
  dxl::FrameParser p(0xFFFF);  // re-stuffing may make the frame longer than the original limit
  p.feed(again);
  auto g = p.next();
  SWARMLOC_FUZZ_CHECK(g.has_value());
  SWARMLOC_FUZZ_CHECK(g->raw.size() == again.size());
  auto back = dxl::decode_status(*g);
  SWARMLOC_FUZZ_CHECK(back.ok());
  SWARMLOC_FUZZ_CHECK(back->id == status->id && back->error == status->error &&
                      back->params == status->params);
  SWARMLOC_FUZZ_CHECK(!p.next().has_value());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(data, size);
  // First byte: the LEN limit, from tiny (every frame too long) to the protocol maximum.
  const std::size_t max_length = 3 + std::size_t{in.byte()} * 4;
  const std::size_t stream_start = size - in.remaining();
  const std::uint8_t* stream = data + stream_start;
  const std::size_t stream_size = in.remaining();

  // Chunked feed: each chunk's length comes from the byte that starts it (1..16).
  dxl::FrameParser chunked(max_length);
  std::vector<Seen> seen_chunked;
  for (std::size_t off = 0; off < stream_size;) {
    const std::size_t n = std::min<std::size_t>(stream_size - off, 1 + (stream[off] & 0x0F));
    chunked.feed({stream + off, n});
    off += n;
    while (auto f = chunked.next()) {
      check_frame(*f, max_length);
      // The frame's bytes are a slice of the input.
      SWARMLOC_FUZZ_CHECK(std::search(stream, stream + stream_size, f->raw.begin(), f->raw.end()) !=
                          stream + stream_size);
      check_status_round_trip(*f);
      seen_chunked.push_back({f->id, f->instruction, {f->raw.begin(), f->raw.end()}});
    }
  }

  dxl::FrameParser bytewise(max_length);
  std::vector<Seen> seen_bytewise;
  for (std::size_t off = 0; off < stream_size; ++off) {
    bytewise.feed({stream + off, 1});
    while (auto f = bytewise.next())
      seen_bytewise.push_back({f->id, f->instruction, {f->raw.begin(), f->raw.end()}});
  }
  SWARMLOC_FUZZ_CHECK(seen_chunked == seen_bytewise);
  SWARMLOC_FUZZ_CHECK(chunked.stats().frames == seen_chunked.size());
  SWARMLOC_FUZZ_CHECK(chunked.buffered() == bytewise.buffered());
  // Every input byte is accounted for: in a frame, skipped as garbage, or still buffered.
  std::size_t in_frames = 0;
  for (const auto& s : seen_chunked) in_frames += s.raw.size();
  SWARMLOC_FUZZ_CHECK(in_frames + chunked.stats().garbage_bytes + chunked.buffered() ==
                      stream_size);

  // Stuffing round trip on the raw stream: unstuff(stuff(x)) == x, and the stuffed form never
  // holds FF FF FD followed by anything but FD.
  std::vector<std::uint8_t> stuffed;
  dxl::append_stuffed(stuffed, {stream, stream_size});
  SWARMLOC_FUZZ_CHECK(dxl::unstuff(stuffed) ==
                      std::vector<std::uint8_t>(stream, stream + stream_size));
  for (std::size_t i = 0; i + 3 < stuffed.size(); ++i)
    if (stuffed[i] == 0xFF && stuffed[i + 1] == 0xFF && stuffed[i + 2] == 0xFD)
      SWARMLOC_FUZZ_CHECK(stuffed[i + 3] == 0xFD);
  return 0;
}
