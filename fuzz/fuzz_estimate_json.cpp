// `swarmloc estimate` problem reader (core/plugin_host problem_json.hpp). Invariants: never
// throws or crashes; an accepted problem survives problem_to_json -> problem_from_json with
// the same units, landmarks and measurements, and serialises to the same JSON again.
#include "fuzz_input.hpp"
#include "swarmloc/plugin_host/problem_json.hpp"

using namespace swarmloc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto p = plugin_host::parse_problem(fuzz::as_text(data, size));
  if (!p) {
    SWARMLOC_FUZZ_CHECK(!p.error().message.empty());
    return 0;
  }
  const nlohmann::json j = plugin_host::problem_to_json(*p);
  auto back = plugin_host::problem_from_json(j);
  if (!back) {
    std::fprintf(stderr, "round trip refused: %s\n", back.error().message.c_str());
    SWARMLOC_FUZZ_CHECK(false);
  }
  SWARMLOC_FUZZ_CHECK(plugin_host::problem_to_json(*back) == j);
  return 0;
}
