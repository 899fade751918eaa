// unit.yaml loader (core/runtime config.hpp, parse_unit_config): a config typed by hand on a
// unit in the field. Invariants: never throws or crashes (yaml-cpp exceptions become errors
// that name the source), and an accepted config passes its own validation.
#include "fuzz_input.hpp"
#include "swarmloc/runtime/config.hpp"

using namespace swarmloc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto c = runtime::parse_unit_config(fuzz::as_text(data, size), "fuzz-unit.yaml");
  if (!c) {
    SWARMLOC_FUZZ_CHECK(c.error().message.find("fuzz-unit.yaml") != std::string::npos);
    return 0;
  }
  SWARMLOC_FUZZ_CHECK(c->validate().ok());
  return 0;
}
