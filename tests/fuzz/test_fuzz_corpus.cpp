// Every file under fuzz/corpus/<target>/ goes through the fuzz target's entry point: the
// e-manual packets, real configs and problems, and each input a fuzzer once crashed on.
// A broken invariant aborts (the test fails), ASan/UBSan/TSan jobs check memory and races.
#include <catch2/catch.hpp>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

// One target per line (clang-format 14 does not settle on a layout for this list).
// clang-format off
#define SWARMLOC_FUZZ_TARGETS(X) \
  X(dxl_packet)                  \
  X(dxl_bus)                     \
  X(mcp2221)                     \
  X(transport_codec)             \
  X(unit_config)                 \
  X(base_config)                 \
  X(scenario)                    \
  X(estimate_json)               \
  X(calibration_json)
// clang-format on

#define SWARMLOC_DECLARE(t) \
  extern "C" int swarmloc_fuzz_replay_##t(const std::uint8_t* data, std::size_t size);
SWARMLOC_FUZZ_TARGETS(SWARMLOC_DECLARE)
#undef SWARMLOC_DECLARE

namespace {

using Entry = int (*)(const std::uint8_t*, std::size_t);

std::size_t replay(const std::string& target, Entry entry) {
  const std::filesystem::path dir = std::filesystem::path(SWARMLOC_FUZZ_CORPUS_DIR) / target;
  REQUIRE(std::filesystem::is_directory(dir));
  std::size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::ifstream in(e.path(), std::ios::binary);
    const std::vector<char> bytes{std::istreambuf_iterator<char>(in),
                                  std::istreambuf_iterator<char>()};
    INFO(e.path().string());
    CHECK(entry(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()) == 0);
    ++n;
  }
  return n;
}

}  // namespace

#define SWARMLOC_REPLAY_TEST(t)                                                   \
  TEST_CASE("fuzz corpus " #t " replays without a crash or a broken invariant") { \
    CHECK(replay(#t, &swarmloc_fuzz_replay_##t) > 0);                             \
  }
SWARMLOC_FUZZ_TARGETS(SWARMLOC_REPLAY_TEST)

TEST_CASE("fuzz targets survive the empty input") {
#define SWARMLOC_EMPTY(t) CHECK(swarmloc_fuzz_replay_##t(nullptr, 0) == 0);
  SWARMLOC_FUZZ_TARGETS(SWARMLOC_EMPTY)
#undef SWARMLOC_EMPTY
}
