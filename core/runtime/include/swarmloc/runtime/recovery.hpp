// When a device fault is a device error, and the way back from one. One lost encoder status
// packet is the bus's business (it retried already); a run of them is a servo that went
// away. The servo's alert bit (Hardware Error Status != 0: an overload or overheating
// shutdown) is cleared only by a REBOOT (XL430 e-manual "Shutdown"), so the next attempt
// reboots the servo before it re-activates the devices. A failed attempt is tried again a
// second later, not sooner: reopening a camera that is not back yet costs the other tasks.
#pragma once

#include <chrono>
#include <functional>

#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/result.hpp"

namespace swarmloc::runtime {

class Recovery {
 public:
  // Consecutive encoder read failures that make a device error.
  static constexpr int kEncoderFailuresForError = 5;
  static constexpr hal::Duration kRetryAfter = std::chrono::seconds(1);

  // An encoder read failed: whether the run of failures is now a device error (the count
  // then starts again).
  bool encoder_failed();
  void encoder_ok() { encoder_failures_ = 0; }
  // The servo raised its alert bit: the next attempt reboots it first.
  void servo_alert() { reboot_needed_ = true; }
  [[nodiscard]] bool reboot_needed() const { return reboot_needed_; }

  // The unit went into error at `now`: the first attempt is due at once.
  void failed(hal::TimePoint now) { next_attempt_ = now; }
  [[nodiscard]] hal::TimePoint next_attempt() const { return next_attempt_; }

  struct Outcome {
    bool attempted = false;  // an attempt was due
    bool rebooted = false;   // the servo was rebooted (its alert cleared)
    hal::Status status;      // the attempt's result: ok = recovered
  };
  // If an attempt is due at `now`: `reboot` first when an alert was seen, then `reactivate`
  // (the reboot reset the servo's RAM: mode, profile and torque must be set again).
  Outcome attempt(hal::TimePoint now, const std::function<hal::Status()>& reboot,
                  const std::function<hal::Status()>& reactivate);

 private:
  int encoder_failures_ = 0;
  bool reboot_needed_ = false;
  hal::TimePoint next_attempt_{};
};

}  // namespace swarmloc::runtime
