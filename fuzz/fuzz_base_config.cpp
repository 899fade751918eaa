// base.yaml loader (core/base base_station.hpp, parse_base_config, which also reads the
// estimator section). Invariants: never throws or crashes, errors name the source, and an
// accepted config passes BaseConfig::validate().
#include "fuzz_input.hpp"
#include "swarmloc/base/base_station.hpp"

using namespace swarmloc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto c = base::parse_base_config(fuzz::as_text(data, size), "fuzz-base.yaml");
  if (!c) {
    SWARMLOC_FUZZ_CHECK(c.error().message.find("fuzz-base.yaml") != std::string::npos);
    return 0;
  }
  SWARMLOC_FUZZ_CHECK(c->validate().ok());
  return 0;
}
