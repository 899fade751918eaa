// The base station's sequence accounting: the cost of one arrival, in order and when every
// number jumps far ahead (a faulty or hostile unit). Both must stay O(window / 64) at most.
//   Arg 0: the jump between consecutive numbers (1 = in order)
#include <benchmark/benchmark.h>

#include "swarmloc/transport/sequence.hpp"

using namespace swarmloc::transport;

namespace {

void BM_Observe(benchmark::State& state) {
  SequenceTracker t;
  const auto jump = static_cast<std::uint64_t>(state.range(0));
  Header h{"S1", 1, 0, 0.0};
  for (auto _ : state) {
    benchmark::DoNotOptimize(t.observe(MessageKind::measurement, h));
    h.seq += jump;
  }
  state.counters["missing"] = static_cast<double>(t.stats("S1", MessageKind::measurement).missing);
}
BENCHMARK(BM_Observe)->Arg(1)->Arg(2)->Arg(4000)->Arg(65536)->Arg(1'000'000);

}  // namespace

BENCHMARK_MAIN();
