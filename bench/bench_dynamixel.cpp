// Dynamixel driver cost. The pty cases run the real termios backend against the simulator
// serving the pty master in a second thread; Google Benchmark's CPU time is that of the
// benchmark thread only, i.e. the driver's CPU per transaction (target: <= 10 us, far below
// the ~70 us wire time of a 4-byte read at 4 Mbit/s).
#include <benchmark/benchmark.h>

#include <memory>

#include "swarmloc/dynamixel/bus.hpp"
#include "swarmloc/dynamixel/control_table.hpp"
#include "swarmloc/dynamixel/sim/sim_bus.hpp"
#include "swarmloc/dynamixel/sim/sim_server.hpp"
#include "swarmloc/dynamixel/sim/sim_stream.hpp"
#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/linux/serial_port.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;

namespace {

void BM_EncodeRead(benchmark::State& state) {
  std::vector<std::uint8_t> out;
  const std::uint8_t params[] = {0x84, 0x00, 0x04, 0x00};
  for (auto _ : state) {
    dxl::encode_instruction_into(out, 1, dxl::Instruction::read, params);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_EncodeRead);

void BM_ParseStatus(benchmark::State& state) {
  const auto pkt = dxl::encode_status(1, 0, std::vector<std::uint8_t>{0xA6, 0, 0, 0});
  dxl::FrameParser parser;
  dxl::StatusPacket st;
  for (auto _ : state) {
    parser.feed(pkt);
    auto f = parser.next();
    dxl::decode_status_into(*f, st);
    benchmark::DoNotOptimize(st.params.data());
  }
}
BENCHMARK(BM_ParseStatus);

// Driver + simulator in one thread on a ManualClock: no I/O at all.
void BM_InMemoryRead4(benchmark::State& state) {
  hal::ManualClock clock;
  dxl::sim::SimBus sim;
  sim.add(1).poke(dxl::reg::baud_rate.address, 1, 6);
  dxl::sim::SimStream stream(sim, clock, 4'000'000);
  dxl::BusOptions o;
  o.baud = 4'000'000;
  dxl::Bus bus(stream, clock, o);
  for (auto _ : state) {
    auto r = bus.read(1, dxl::reg::present_position.address, 4);
    if (!r) state.SkipWithError(r.error().describe().c_str());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_InMemoryRead4);

struct PtyRig {
  dxl::sim::SimBus sim;
  hal::sys::PtyPair pty;
  std::unique_ptr<dxl::sim::SimServer> server;
  std::unique_ptr<hal::ByteStream> port;
  std::unique_ptr<dxl::Bus> bus;
  std::string error;

  explicit PtyRig(int n) {
    for (int id = 1; id <= n; ++id) {
      auto& s = sim.add(static_cast<std::uint8_t>(id));
      s.poke(dxl::reg::baud_rate.address, 1, 6);          // 4 Mbit/s
      s.poke(dxl::reg::return_delay_time.address, 1, 0);  // as tuned for a fast bus
    }
    auto p = hal::sys::open_pty_master();
    if (!p) {
      error = p.error().describe();
      return;
    }
    pty = std::move(*p);
    server = std::make_unique<dxl::sim::SimServer>(sim, *pty.master, hal::SystemClock::instance());
    server->start();
    auto sp = hal::sys::open_serial_port(pty.slave_path, {4'000'000, true, std::nullopt});
    if (!sp) {
      error = sp.error().describe();
      return;
    }
    port = std::move(*sp);
    dxl::BusOptions o;
    o.baud = 4'000'000;
    o.max_return_delay = 0us;
    o.margin = 50ms;
    bus = std::make_unique<dxl::Bus>(*port, hal::SystemClock::instance(), o);
  }
  ~PtyRig() {
    if (server) server->stop();
  }
};

void BM_PtyRead4(benchmark::State& state) {
  PtyRig rig(1);
  if (!rig.error.empty()) {
    state.SkipWithError(rig.error.c_str());
    return;
  }
  for (auto _ : state) {
    auto r = rig.bus->read(1, dxl::reg::present_position.address, 4);
    if (!r) state.SkipWithError(r.error().describe().c_str());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PtyRead4)->UseRealTime();

void BM_PtySyncRead4x4(benchmark::State& state) {
  PtyRig rig(4);
  if (!rig.error.empty()) {
    state.SkipWithError(rig.error.c_str());
    return;
  }
  const std::uint8_t ids[] = {1, 2, 3, 4};
  for (auto _ : state) {
    auto r = rig.bus->sync_read(dxl::reg::present_position.address, 4, ids);
    if (!r) state.SkipWithError(r.error().describe().c_str());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PtySyncRead4x4)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
