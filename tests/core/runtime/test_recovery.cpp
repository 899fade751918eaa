// When a device fault becomes a device error, and how the unit tries to get back.
#include <catch2/catch.hpp>

#include "swarmloc/runtime/recovery.hpp"

using namespace swarmloc;
using namespace std::chrono_literals;
using runtime::Recovery;

namespace {

const hal::TimePoint t0 = hal::TimePoint{} + 10s;

struct Devices {
  int reboots = 0, activations = 0;
  hal::Status reboot_result, activate_result;
  std::function<hal::Status()> reboot() {
    return [this] {
      ++reboots;
      return reboot_result;
    };
  }
  std::function<hal::Status()> activate() {
    return [this] {
      ++activations;
      return activate_result;
    };
  }
};

}  // namespace

TEST_CASE("recovery: a run of encoder failures is a device error, one lost packet is not") {
  Recovery r;
  for (int i = 1; i < Recovery::kEncoderFailuresForError; ++i) CHECK_FALSE(r.encoder_failed());
  CHECK(r.encoder_failed());
  CHECK_FALSE(r.encoder_failed());  // the count starts again
  for (int i = 0; i < 3; ++i) (void)r.encoder_failed();
  r.encoder_ok();  // a good read ends the run
  for (int i = 1; i < Recovery::kEncoderFailuresForError; ++i) CHECK_FALSE(r.encoder_failed());
}

TEST_CASE("recovery: the first attempt is due at once, a failed one a second later") {
  Recovery r;
  Devices d;
  r.failed(t0);
  CHECK_FALSE(r.attempt(t0 - 1ms, d.reboot(), d.activate()).attempted);
  d.activate_result = hal::make_error(hal::ErrorKind::io, "camera not back");
  auto out = r.attempt(t0, d.reboot(), d.activate());
  CHECK(out.attempted);
  CHECK_FALSE(out.status.ok());
  CHECK(r.next_attempt() == t0 + Recovery::kRetryAfter);
  CHECK_FALSE(r.attempt(t0 + 999ms, d.reboot(), d.activate()).attempted);
  d.activate_result = {};
  out = r.attempt(t0 + 1s, d.reboot(), d.activate());
  CHECK(out.status.ok());
  CHECK(d.activations == 2);
  CHECK(d.reboots == 0);  // no alert seen: no reboot
}

TEST_CASE("recovery: after the servo's alert the attempt reboots it before re-activating, once") {
  Recovery r;
  Devices d;
  r.servo_alert();
  r.failed(t0);
  d.reboot_result = hal::make_error(hal::ErrorKind::timeout, "no status");
  auto out = r.attempt(t0, d.reboot(), d.activate());
  CHECK_FALSE(out.rebooted);
  CHECK(d.activations == 0);  // not re-activated while the shutdown stands
  CHECK(r.reboot_needed());
  d.reboot_result = {};
  out = r.attempt(t0 + 1s, d.reboot(), d.activate());
  CHECK(out.rebooted);
  CHECK(out.status.ok());
  CHECK(d.activations == 1);
  CHECK_FALSE(r.reboot_needed());
  r.failed(t0 + 2s);
  (void)r.attempt(t0 + 2s, d.reboot(), d.activate());
  CHECK(d.reboots == 2);  // the failed one and the good one, none after
}
