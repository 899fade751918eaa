// adjtimex(2) in read-only mode: what `time: {source: system}` checks before it measures.
#include <catch2/catch.hpp>

#include "swarmloc/hal/linux/kernel_clock.hpp"

TEST_CASE("the kernel's realtime-clock discipline reads without privilege and with sane bounds") {
  auto s = swarmloc::hal::sys::read_kernel_clock_status();
  REQUIRE(s.ok());
  // Whether a daemon has the clock locked depends on the machine; the bounds do not.
  CHECK(s->max_error_s >= 0.0);
  CHECK(s->max_error_s <= 16.0);  // kernel/time/ntp.c caps maxerror at NTP_PHASE_LIMIT, 16 s
  CHECK(s->est_error_s >= 0.0);
  CHECK(std::abs(s->freq_ppm) <=
        500.0);  // MAXFREQ: the kernel refuses a larger frequency correction
  if (!s->synchronized)
    WARN("this machine's realtime clock is not synchronized (no NTP/PTP daemon locked)");
}
