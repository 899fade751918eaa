// Transport payload decoder (core/transport codec.hpp): every MQTT payload from the network
// goes through decode() before the base or a unit looks at it.
// Invariants: decode() never throws or crashes; a payload it accepts passes validate(),
// encodes again (unless the canonical form outgrows the payload limit), and that encoding
// decodes to the same message and re-encodes byte for byte the same (a fixed point).
#include <string>

#include "fuzz_input.hpp"
#include "swarmloc/transport/codec.hpp"

using namespace swarmloc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto payload = fuzz::as_text(data, size);
  auto m = transport::decode(payload);
  if (!m) {
    SWARMLOC_FUZZ_CHECK(m.error().kind == hal::ErrorKind::protocol);
    SWARMLOC_FUZZ_CHECK(!m.error().message.empty());
    return 0;
  }
  SWARMLOC_FUZZ_CHECK(transport::validate(*m).ok());
  auto text = transport::encode(*m);
  if (!text) {
    SWARMLOC_FUZZ_CHECK(text.error().message.find("exceeds") != std::string::npos);
    return 0;
  }
  auto again = transport::decode(*text);
  SWARMLOC_FUZZ_CHECK(again.ok());
  SWARMLOC_FUZZ_CHECK(transport::kind_of(*again) == transport::kind_of(*m));
  auto text2 = transport::encode(*again);
  SWARMLOC_FUZZ_CHECK(text2.ok() && *text2 == *text);
  return 0;
}
