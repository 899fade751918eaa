// `swarmloc estimate` problem reader (core/estimator problem_json.hpp). Invariants: never
// throws or crashes; an accepted problem survives problem_to_json -> problem_from_json with
// the same units, landmarks and measurements, and serialises to the same JSON again.
#include "fuzz_input.hpp"
#include "swarmloc/estimator/problem_json.hpp"

using namespace swarmloc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto p = estimator::parse_problem(fuzz::as_text(data, size));
  if (!p) {
    SWARMLOC_FUZZ_CHECK(!p.error().message.empty());
    return 0;
  }
  const nlohmann::json j = estimator::problem_to_json(*p);
  auto back = estimator::problem_from_json(j);
  if (!back) {
    std::fprintf(stderr, "round trip refused: %s\n", back.error().message.c_str());
    SWARMLOC_FUZZ_CHECK(false);
  }
  SWARMLOC_FUZZ_CHECK(estimator::problem_to_json(*back) == j);
  return 0;
}
