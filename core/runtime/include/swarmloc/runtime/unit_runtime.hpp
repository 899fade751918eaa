// The per-unit pipeline: camera frame -> detector -> servo controller;
// encoder (100 Hz) and LiDAR (20 Hz, only inside the base station's slots) samples into
// time-stamped buffers; at the image's mid-exposure time: ρ = f⁻¹(LiDAR) + R (§3.4.2.1),
// θ = encoder(t_image) + pixel bearing (§3.3.3), σρ/σθ from the unit's characterization
// tables, target id, timestamp in swarm time, sequence number -> publish.
//
// Time (core/timesync swarm_time.hpp): every device time stays on the unit's clock; the image
// time is converted to swarm time once, at publish, and schedule slots are read in swarm time.
// Until the unit can tell swarm time (in-band exchanges with the base, or a disciplined system
// clock) its LiDAR stays dark under the schedule and nothing is published; the log says so
// ("waiting for time sync with base ...") when it starts waiting and every 30 s after.
//
// A unit with several targets cycles through them: search, acquire (lock_frames centred
// detections), take K readings, next. A target not found within target_timeout is skipped.
// Target selection: when the base's schedule slots name targets (its assignment, see
// core/base assignment.hpp), the unit cycles through exactly those of its configured targets,
// in the order named, finishing the current visit if that target stays named; slots that name
// none leave it cycling through all its configured targets. A slot's pointing hint (the
// base's expected bearing of the target) starts the visit's search there (servo_controller.hpp).
//
// Lifecycle (after ros2_control): unconfigured -configure-> inactive -activate->
// active -(device error)-> error -recover-> active | -stop-> finished. Nothing is commanded
// while inactive; every transition is logged. The runtime is driven by step(): it runs every
// task due at the clock's time and returns when the next one is due, so `swarmloc unit`
// sleeps on the SystemClock between steps and the simulator advances a ManualClock instead.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "swarmloc/control/head_servo.hpp"
#include "swarmloc/control/measurement_buffer.hpp"
#include "swarmloc/control/servo_controller.hpp"
#include "swarmloc/dynamixel/xl430.hpp"
#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/video.hpp"
#include "swarmloc/lidar_lite_v3/lidar_lite_v3.hpp"
#include "swarmloc/runtime/config.hpp"
#include "swarmloc/runtime/log.hpp"
#include "swarmloc/timesync/swarm_time.hpp"
#include "swarmloc/transport/transport.hpp"
#include "swarmloc/vision/particle_detector.hpp"

namespace swarmloc::runtime {

enum class State : std::uint8_t { unconfigured, inactive, active, error, finished };
std::string_view to_string(State s) noexcept;

enum class TargetPhase : std::uint8_t { search, acquire, measure };
std::string_view to_string(TargetPhase p) noexcept;

// The XL430 as the controller's HeadServo (position mode, 0..4095).
class Xl430HeadServo final : public control::HeadServo {
 public:
  explicit Xl430HeadServo(dxl::Xl430& servo) : servo_(servo) {}
  hal::Result<std::int32_t> present_position_steps() override { return servo_.present_position_steps(); }
  hal::Status set_goal_position_steps(std::int32_t steps) override { return servo_.set_goal_position_steps(steps); }
  [[nodiscard]] dxl::Xl430& device() { return servo_; }

 private:
  dxl::Xl430& servo_;
};

struct UnitDevices {
  dxl::Xl430* servo = nullptr;
  lidar::LidarLiteV3* lidar = nullptr;
  hal::VideoSource* camera = nullptr;
};

struct RuntimeStats {
  std::uint64_t frames = 0;
  std::uint64_t detections = 0;
  std::uint64_t encoder_samples = 0;
  std::uint64_t lidar_readings = 0;
  std::uint64_t lidar_invalid = 0;       // weak return, device-invalid, or taken while slewing
  std::uint64_t lidar_not_scheduled = 0; // periods skipped: outside the base's slots
  std::uint64_t measurements = 0;        // published
  std::uint64_t measurements_dropped = 0;  // image times with no valid LiDAR/encoder data
  std::uint64_t measurements_unsynced = 0; // readings dropped: no swarm time for their image time
  std::uint64_t lidar_unsynced = 0;        // LiDAR periods skipped: no swarm time to read the slots in
  std::uint64_t publish_failures = 0;
  std::uint64_t targets_completed = 0;
  std::uint64_t targets_timed_out = 0;
  // Frame deadlines (two detector periods) that passed without a frame. Not a device error:
  // the camera session decides when silence means a stalled camera and reopens it
  // (camera.reopen_after_timeouts); the unit goes on with its other tasks meanwhile.
  std::uint64_t frame_timeouts = 0;
  std::uint64_t camera_reopens = 0;       // by the camera session after that many timeouts in a row
  std::uint64_t device_errors = 0;
  std::uint64_t recoveries = 0;
  std::uint64_t retargets = 0;            // target cycles changed by the base's assignment
  std::uint64_t unknown_assigned = 0;     // schedules naming a target the config has no colours for
  // The servo's alert bit (Hardware Error Status != 0, e.g. overload): the unit reboots it
  // (REBOOT is the only way out of a shutdown, e-manual "Shutdown") and re-applies its config.
  std::uint64_t servo_hardware_errors = 0;
  std::uint64_t servo_reboots = 0;
  // Searches (one per visit that had to look for its target) and the base's pointing hints:
  // searches started at a hint, how many saw the target at that first stop, how many covered
  // the hinted region in vain and went on with the blind sweep.
  std::uint64_t searches = 0;
  std::uint64_t hinted_searches = 0;
  std::uint64_t hint_first_stop_hits = 0;
  std::uint64_t hint_fallbacks = 0;
};

class UnitRuntime {
 public:
  UnitRuntime(UnitConfig config, UnitDevices devices, transport::Transport& transport, hal::Clock& clock,
              LogSink log = stderr_sink());
  ~UnitRuntime();
  UnitRuntime(const UnitRuntime&) = delete;
  UnitRuntime& operator=(const UnitRuntime&) = delete;

  // unconfigured -> inactive: validates the config, builds one detector per target, probes
  // and initializes the LiDAR, pings the servo, subscribes to its schedule and pose.
  hal::Status configure();
  // inactive -> active: position mode, torque on, camera streaming.
  hal::Status activate();
  // Runs every task due now; returns the time the next one is due. In `error` it attempts a
  // recovery (re-activating the devices) at most once per second.
  hal::Result<hal::TimePoint> step();
  // Steps until `until` (sleeping on the clock in between) or until stop().
  hal::Status run_until(hal::TimePoint until);
  // -> finished: torque off, camera stopped. Idempotent.
  void stop();

  [[nodiscard]] State state() const noexcept { return state_; }
  [[nodiscard]] const RuntimeStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const UnitConfig& config() const noexcept { return config_; }
  [[nodiscard]] const std::string& current_target() const;
  [[nodiscard]] TargetPhase phase() const noexcept { return phase_; }
  [[nodiscard]] std::uint64_t epoch() const noexcept { return epoch_; }
  // The newest measurement this runtime published, if any (fault recovery watches it).
  [[nodiscard]] const std::optional<transport::Measurement>& last_measurement() const noexcept { return last_measurement_; }
  // The newest pose of this unit the base station published, if any.
  [[nodiscard]] const std::optional<transport::PoseEstimate>& last_pose() const noexcept { return pose_; }
  // Whether the LiDAR may fire at `t` (always, when the config does not require a schedule).
  [[nodiscard]] bool lidar_allowed(hal::TimePoint t) const;
  // Swarm time: the state, the quality (as sent to the base), a local time converted (nullopt
  // unless synced), the source itself (nullptr before configure()).
  [[nodiscard]] timesync::SyncState sync_state() const;
  [[nodiscard]] transport::SyncReport sync_report() const;
  [[nodiscard]] std::optional<double> swarm_seconds(hal::TimePoint t) const;
  [[nodiscard]] const timesync::SwarmTime* swarm_time() const { return time_.get(); }

  // Restarts the target cycle at configured target `index` (a new K readings): the simulator's
  // "the landmark was moved" (§5.1.1) and an operator's re-measure. A target outside the
  // assigned cycle restarts at the cycle's first.
  void restart_cycle(std::size_t index = 0);
  // The configured targets the unit cycles through now, in order (ids).
  [[nodiscard]] std::vector<std::string> active_targets() const;
  // Called for every published measurement (the simulator records truth beside it).
  void set_measurement_listener(std::function<void(const transport::Measurement&)> listener) {
    listener_ = std::move(listener);
  }
  // The listener, so a restarted runtime (the harness's process restart) keeps reporting.
  [[nodiscard]] const std::function<void(const transport::Measurement&)>& measurement_listener() const {
    return listener_;
  }

 private:
  struct PendingImage {
    hal::TimePoint t;       // mid-exposure
    double bearing_rad;     // pixel bearing from p_c
    std::size_t target;
  };
  void transition(State to, std::string_view why);
  void log(LogLevel level, const std::string& line) const;
  void device_error(const hal::Error& e, std::string_view what);
  hal::Status do_activate();
  hal::Status sample_encoder(hal::TimePoint now);
  hal::Status sample_lidar(hal::TimePoint now);
  hal::Status process_frame(hal::TimePoint now);
  void resolve_pending(hal::TimePoint now);
  void next_target(bool completed);
  void apply_assignment(const std::vector<transport::ScheduleSlot>& slots);
  // Hands the controller the current target's pointing hint from the schedule (or none).
  void arm_search_hint();
  void set_phase(TargetPhase p);
  [[nodiscard]] bool synced(hal::TimePoint t) const;
  // The swarm-time source's turn: sends what is due, logs state changes; returns when next due.
  hal::TimePoint sync_step(hal::TimePoint now);
  void watch_sync(hal::TimePoint now);

  UnitConfig config_;
  UnitDevices devices_;
  transport::Transport& transport_;
  hal::Clock& clock_;
  LogSink log_;
  State state_ = State::unconfigured;
  std::unique_ptr<Xl430HeadServo> head_;
  control::MeasurementBuffer encoder_;
  control::MeasurementBuffer lidar_;
  std::unique_ptr<control::ServoController> controller_;
  control::SlewGate slew_gate_;
  std::vector<std::unique_ptr<vision::ParticleDetector>> detectors_;
  dxl::AngleMap angles_;

  hal::Duration encoder_period_, lidar_period_, detector_period_;
  hal::TimePoint next_encoder_{}, next_lidar_{}, next_frame_{}, next_recovery_{};

  std::size_t target_ = 0;
  TargetPhase phase_ = TargetPhase::search;
  hal::TimePoint target_started_{};
  int locked_ = 0;
  int encoder_failures_ = 0;
  bool servo_reboot_needed_ = false;  // a hardware error was seen: reboot before re-activating
  int readings_ = 0;  // published for the current target visit
  std::deque<PendingImage> pending_;

  std::vector<transport::ScheduleSlot> slots_;
  std::optional<transport::PoseEstimate> pose_;
  std::optional<transport::Measurement> last_measurement_;
  std::uint64_t epoch_ = 0;
  std::uint64_t seq_ = 0;
  std::uint32_t last_frame_sequence_ = 0;
  hal::TimePoint last_frame_stamp_{};
  bool have_frame_ = false;
  std::uint32_t timeouts_in_a_row_ = 0;
  RuntimeStats stats_;
  std::function<void(const transport::Measurement&)> listener_;
  std::vector<std::size_t> active_;  // indices into config_.targets, the cycle's order
  std::size_t cycle_pos_ = 0;        // target_ == active_[cycle_pos_]
  bool visit_hinted_ = false;        // the current visit's search was given a hint
  std::unique_ptr<timesync::SwarmTime> time_;
  timesync::SyncState sync_state_ = timesync::SyncState::waiting;
  hal::TimePoint next_reminder_{}, synced_since_{}, next_schedule_reminder_{};
};

}  // namespace swarmloc::runtime
