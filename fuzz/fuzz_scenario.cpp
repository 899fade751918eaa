// Scenario YAML loader (sim/world scenario.hpp, parse_scenario). Invariants: never throws or
// crashes, and errors name the file.
#include "fuzz_input.hpp"
#include "swarmloc/sim/scenario.hpp"

using namespace swarmloc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto s = sim::parse_scenario(fuzz::as_text(data, size), "fuzz-scenario.yaml");
  if (!s) SWARMLOC_FUZZ_CHECK(s.error().message.find("fuzz-scenario.yaml") != std::string::npos);
  return 0;
}
