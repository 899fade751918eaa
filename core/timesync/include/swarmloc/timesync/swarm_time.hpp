// Swarm time on a unit: the base station's clock, as this unit's clock can tell it.
//
// Every time that crosses the transport is swarm time. Device times (frame stamps, encoder
// and LiDAR samples) stay on the unit's own monotonic clock and are converted once, when a
// measurement is published; schedule slots are compared in swarm time against the converted
// local time, so the newest fit applies to them too. Two sources (unit.yaml `time:`):
//   - in_band (default): a time_request every `period_s` (every `fast_period_s` until synced,
//     every `warmup_period_s` while the drift is learnt), answered by the base's TimeServer;
//     ClockSync fits offset and drift (clock_sync.hpp). A reply from a new base epoch (the base
//     restarted) starts the fit again.
//   - system: the deployment disciplines every machine's realtime clock (chrony, linuxptp); swarm
//     time is CLOCK_REALTIME, valid only while the kernel reports it synchronized within
//     `max_error_ms` (adjtimex). The base must then run with `time: {source: system}` too.
// Until synced a unit does not fire its LiDAR under the schedule and publishes no measurement
// (a reading whose time cannot be told in swarm time is dropped and counted, never sent with a
// local time).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "swarmloc/config/yaml_reader.hpp"
#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/result.hpp"
#include "swarmloc/timesync/clock_sync.hpp"
#include "swarmloc/transport/transport.hpp"

namespace swarmloc::timesync {

// `time.source` of unit.yaml and base.yaml; the table is how it is read and printed.
enum class TimeSource : std::uint8_t { in_band, system };
inline constexpr config::Name<TimeSource> kTimeSources[] = {{"in_band", TimeSource::in_band},
                                                            {"system", TimeSource::system}};
std::string_view to_string(TimeSource source) noexcept;

struct TimeSyncConfig {
  TimeSource source = TimeSource::in_band;
  double period_s = 2.0;         // in_band: one exchange this often once the drift is learnt ...
  double warmup_period_s = 0.5;  // ... this often while it is (the first 64 accepted samples) ...
  double fast_period_s = 0.1;    // ... and this often until synced
  double stale_after_s = 60.0;   // in_band: no accepted sample for this long = not synced
  double max_error_ms = 50.0;    // system: the kernel's maxerror must be at most this
  ClockSyncConfig fit;           // min_samples etc. (clock_sync.hpp)

  [[nodiscard]] ExchangePace pace() const {
    return {fast_period_s, warmup_period_s, ExchangePace{}.warmup_samples, period_s};
  }
  // Errors read "<where>.time.<key>: <why>".
  [[nodiscard]] hal::Status validate(std::string_view where) const;
};

enum class SyncState : std::uint8_t { waiting, synced, stale };
std::string_view to_string(SyncState s) noexcept;

struct SyncCounters {
  std::uint64_t requests = 0;   // time_requests sent
  std::uint64_t replies = 0;    // replies matched to a request of this run
  std::uint64_t unmatched = 0;  // replies to an earlier run or an unknown/expired request
  std::uint64_t accepted = 0, rejected = 0;  // samples, by ClockSync
  std::uint64_t steps = 0;                   // the fit restarted on a reference step
  std::uint64_t base_restarts = 0;           // a reply from a new base epoch
};

class SwarmTime {
 public:
  virtual ~SwarmTime() = default;
  // Called from the owner's loop; sends what is due. Returns when it next wants to run.
  virtual hal::TimePoint step(hal::TimePoint now) = 0;
  [[nodiscard]] virtual SyncState state(hal::TimePoint now) const = 0;
  // Swarm seconds of a local time; nullopt while there is no estimate at all. A caller that
  // publishes checks state() == synced first.
  [[nodiscard]] virtual std::optional<double> to_swarm(hal::TimePoint local) const = 0;
  [[nodiscard]] virtual std::optional<hal::TimePoint> to_local(double swarm_s) const = 0;
  [[nodiscard]] virtual transport::SyncReport report(hal::TimePoint now) const = 0;
  // One line on why the state is not `synced` (or how good it is when it is).
  [[nodiscard]] virtual std::string describe(hal::TimePoint now) const = 0;
  [[nodiscard]] virtual const SyncCounters& counters() const = 0;
};

// The in-band client: needs the transport (its replies arrive through poll()).
class InBandTimeSync final : public SwarmTime {
 public:
  // `epoch` is the unit's run (replies to an earlier run are ignored). `notice` gets one line
  // per event a person should see (base restarted, reference stepped).
  InBandTimeSync(TimeSyncConfig config, std::string unit, std::uint64_t epoch,
                 transport::Transport& transport, hal::Clock& clock,
                 std::function<void(const std::string&)> notice = {});
  hal::Status subscribe();  // to this unit's time_reply

  hal::TimePoint step(hal::TimePoint now) override;
  [[nodiscard]] SyncState state(hal::TimePoint now) const override;
  [[nodiscard]] std::optional<double> to_swarm(hal::TimePoint local) const override;
  [[nodiscard]] std::optional<hal::TimePoint> to_local(double swarm_s) const override;
  [[nodiscard]] transport::SyncReport report(hal::TimePoint now) const override;
  [[nodiscard]] std::string describe(hal::TimePoint now) const override;
  [[nodiscard]] const SyncCounters& counters() const override { return counters_; }
  [[nodiscard]] const ClockSync& fit() const { return sync_; }

 private:
  void on_reply(const transport::TimeReply& r);

  TimeSyncConfig config_;
  std::string unit_;
  std::uint64_t epoch_;
  transport::Transport& transport_;
  hal::Clock& clock_;
  std::function<void(const std::string&)> notice_;
  ClockSync sync_;
  std::uint64_t seq_ = 0;
  std::map<std::uint64_t, hal::TimePoint> pending_;  // request seq -> t1 (local)
  std::uint64_t base_epoch_ = 0;
  hal::TimePoint next_request_ = hal::TimePoint::min();
  SyncCounters counters_;
};

// The kernel's view of its realtime clock (hal/linux/kernel_clock.hpp), injected for tests.
struct KernelClock {
  bool synchronized = false;
  double max_error_s = 0, est_error_s = 0, freq_ppm = 0;
};
using KernelClockReader = std::function<hal::Result<KernelClock>()>;

class SystemTimeSource final : public SwarmTime {
 public:
  SystemTimeSource(TimeSyncConfig config, hal::Clock& local, const hal::Clock& realtime,
                   KernelClockReader kernel);

  hal::TimePoint step(hal::TimePoint now) override;  // re-reads the kernel's status once a second
  [[nodiscard]] SyncState state(hal::TimePoint now) const override;
  [[nodiscard]] std::optional<double> to_swarm(hal::TimePoint local) const override;
  [[nodiscard]] std::optional<hal::TimePoint> to_local(double swarm_s) const override;
  [[nodiscard]] transport::SyncReport report(hal::TimePoint now) const override;
  [[nodiscard]] std::string describe(hal::TimePoint now) const override;
  [[nodiscard]] const SyncCounters& counters() const override { return counters_; }

 private:
  [[nodiscard]] double offset_s() const;  // realtime − local, read now

  TimeSyncConfig config_;
  hal::Clock& local_;
  const hal::Clock& realtime_;
  KernelClockReader kernel_;
  std::optional<KernelClock> status_;
  std::string status_error_;
  hal::TimePoint next_check_ = hal::TimePoint::min();
  SyncCounters counters_;
};

// Seconds of a TimePoint (its count since the clock's epoch).
inline double seconds_of(hal::TimePoint t) {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}
inline hal::TimePoint time_point_of(double s) {
  return hal::TimePoint{
      std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double>(s))};
}

}  // namespace swarmloc::timesync
