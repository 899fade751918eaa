// The termios backend on a pty: the floor under every Dynamixel transaction that runs against
// the pty-hosted simulator (the kernel's pty hand-over plus our ppoll/read/write per call).
#include <benchmark/benchmark.h>

#include <array>
#include <stdexcept>
#include <vector>

#include "swarmloc/hal/linux/serial_port.hpp"

using namespace swarmloc::hal;
using namespace std::chrono_literals;

namespace {

struct Pty {
  Pty() {
    auto p = sys::open_pty_master();
    if (!p) throw std::runtime_error(p.error().describe());
    master = std::move(p->master);
    sys::SerialOptions o;
    o.baud = 1000000;
    auto c = sys::open_serial_port(p->slave_path, o);
    if (!c) throw std::runtime_error(c.error().describe());
    client = std::move(c).value();
  }
  std::unique_ptr<ByteStream> master;
  std::unique_ptr<ByteStream> client;
};

bool read_exactly(ByteStream& s, std::span<std::uint8_t> out) {
  std::size_t got = 0;
  const auto deadline = SystemClock::instance().now() + 1s;
  while (got < out.size()) {
    auto r = s.read_some(out.subspan(got), deadline);
    if (!r) return false;
    got += *r;
  }
  return true;
}

// Request out, reply back: what one Dynamixel read costs on the pty before any protocol work.
void BM_PtyRoundTrip(benchmark::State& state) {
  Pty pty;
  std::vector<std::uint8_t> request(static_cast<std::size_t>(state.range(0)), 0x5A);
  std::vector<std::uint8_t> in(request.size());
  for (auto _ : state) {
    if (!pty.client->write(request) || !read_exactly(*pty.master, in) || !pty.master->write(in) ||
        !read_exactly(*pty.client, in)) {
      state.SkipWithError("pty round trip failed");
      break;
    }
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * state.range(0) * 2);
}
BENCHMARK(BM_PtyRoundTrip)->Arg(1)->Arg(14)->Arg(256)->UseRealTime();

// A read whose deadline has passed and nothing waiting: the cost of a "timeout" check.
void BM_ReadSomeExpired(benchmark::State& state) {
  Pty pty;
  std::array<std::uint8_t, 16> buf{};
  const auto past = SystemClock::instance().now() - 1s;
  for (auto _ : state) benchmark::DoNotOptimize(pty.client->read_some(buf, past).ok());
}
BENCHMARK(BM_ReadSomeExpired);

void BM_FlushInput(benchmark::State& state) {
  Pty pty;
  for (auto _ : state) benchmark::DoNotOptimize(pty.client->flush_input().ok());
}
BENCHMARK(BM_FlushInput);

}  // namespace

BENCHMARK_MAIN();
