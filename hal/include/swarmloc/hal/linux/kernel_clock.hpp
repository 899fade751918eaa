// What the kernel says about its realtime clock's discipline (adjtimex(2), read-only): whether
// an NTP/PTP daemon (chrony, ntpd, linuxptp's phc2sys) has it synchronized, and its error bounds.
// `time: {source: system}` refuses to measure while this says unsynchronized.
#pragma once

#include "swarmloc/hal/result.hpp"

namespace swarmloc::hal::sys {

struct KernelClockStatus {
  bool synchronized = false;  // STA_UNSYNC clear and adjtimex did not return TIME_ERROR
  double max_error_s = 0.0;   // timex.maxerror: the daemon's bound on the clock's error
  double est_error_s = 0.0;   // timex.esterror: its estimate of the error
  double freq_ppm = 0.0;      // timex.freq: the frequency correction in force
};

// adjtimex with modes = 0 changes nothing and needs no privilege.
Result<KernelClockStatus> read_kernel_clock_status();

}  // namespace swarmloc::hal::sys
