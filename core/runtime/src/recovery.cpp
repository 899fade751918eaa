#include "swarmloc/runtime/recovery.hpp"

namespace swarmloc::runtime {

bool Recovery::encoder_failed() {
  if (++encoder_failures_ < kEncoderFailuresForError) return false;
  encoder_failures_ = 0;
  return true;
}

Recovery::Outcome Recovery::attempt(hal::TimePoint now, const std::function<hal::Status()>& reboot,
                                    const std::function<hal::Status()>& reactivate) {
  Outcome out;
  if (now < next_attempt_) return out;
  out.attempted = true;
  if (reboot_needed_) {
    out.status = reboot();
    if (out.status) {
      out.rebooted = true;
      reboot_needed_ = false;
    }
  }
  if (out.status) out.status = reactivate();
  if (!out.status) next_attempt_ = now + kRetryAfter;
  return out;
}

}  // namespace swarmloc::runtime
