// `swarmloc calibrate` input reader (core/plugin_host calibration_json.hpp). Invariants: never
// throws or crashes; an accepted input has finite numbers and positive sigmas at every point.
#include <cmath>

#include "fuzz_input.hpp"
#include "swarmloc/plugin_host/calibration_json.hpp"

using namespace swarmloc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto c = plugin_host::parse_calibration_input(fuzz::as_text(data, size));
  if (!c) {
    SWARMLOC_FUZZ_CHECK(!c.error().message.empty());
    return 0;
  }
  SWARMLOC_FUZZ_CHECK(std::isfinite(c->initial.x_mm) && std::isfinite(c->initial.y_mm) &&
                      std::isfinite(c->initial.phi_rad));
  for (const auto& pt : c->points) {
    SWARMLOC_FUZZ_CHECK(pt.landmark_mm.allFinite());
    SWARMLOC_FUZZ_CHECK(std::isfinite(pt.z.rho_mm) && std::isfinite(pt.z.theta_rad));
    SWARMLOC_FUZZ_CHECK(pt.z.sigma_rho_mm > 0 && pt.z.sigma_theta_rad > 0);
    SWARMLOC_FUZZ_CHECK(std::isfinite(pt.z.sigma_rho_mm) && std::isfinite(pt.z.sigma_theta_rad));
  }
  return 0;
}
