#include "swarmloc/hal/linux/kernel_clock.hpp"

#include <sys/timex.h>

#include <cerrno>

namespace swarmloc::hal::sys {

Result<KernelClockStatus> read_kernel_clock_status() {
  timex tx{};
  tx.modes = 0;  // read only
  const int state = adjtimex(&tx);
  if (state < 0) return errno_error("adjtimex", errno);
  KernelClockStatus s;
  // TIME_ERROR: "the clock is not synchronized" (adjtimex(2)); STA_UNSYNC is what chrony and
  // ntpd clear once they have locked and set again when they lose their sources.
  s.synchronized = state != TIME_ERROR && (tx.status & STA_UNSYNC) == 0;
  s.max_error_s = static_cast<double>(tx.maxerror) * 1e-6;  // microseconds
  s.est_error_s = static_cast<double>(tx.esterror) * 1e-6;
  s.freq_ppm = static_cast<double>(tx.freq) / 65536.0;  // ppm with a 16-bit fraction
  return s;
}

}  // namespace swarmloc::hal::sys
