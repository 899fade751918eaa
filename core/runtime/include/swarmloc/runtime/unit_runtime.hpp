// One unit's pipeline as a lifecycle (docs/runtime.md "Lifecycle"): camera frame -> detector
// -> servo controller, encoder and LiDAR samples into time-stamped buffers, a measurement at
// each locked image's time -> publish. It wires the devices to its parts (TargetCycle,
// PeriodicTask, Recovery, the swarm-time source) and is driven by step().
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "swarmloc/control/head_servo.hpp"
#include "swarmloc/control/servo_controller.hpp"
#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/video.hpp"
#include "swarmloc/lidar_lite_v3/lidar_lite_v3.hpp"
#include "swarmloc/parallel/pool.hpp"
#include "swarmloc/runtime/config.hpp"
#include "swarmloc/runtime/log.hpp"
#include "swarmloc/runtime/periodic_task.hpp"
#include "swarmloc/runtime/recovery.hpp"
#include "swarmloc/runtime/target_cycle.hpp"
#include "swarmloc/runtime/xl430_head.hpp"
#include "swarmloc/sensing/measurement_buffer.hpp"
#include "swarmloc/timesync/swarm_time.hpp"
#include "swarmloc/transport/epoch.hpp"
#include "swarmloc/transport/transport.hpp"
#include "swarmloc/vision/image.hpp"
#include "swarmloc/vision/particle_detector.hpp"

namespace swarmloc::runtime {

enum class State : std::uint8_t { unconfigured, inactive, active, error, finished };
std::string_view to_string(State s) noexcept;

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
  std::uint64_t lidar_invalid = 0;          // weak return, device-invalid, or taken while slewing
  std::uint64_t lidar_not_scheduled = 0;    // periods skipped: outside the base's slots
  std::uint64_t measurements = 0;           // published
  std::uint64_t measurements_dropped = 0;   // image times with no valid LiDAR/encoder data
  std::uint64_t measurements_unsynced = 0;  // readings dropped: no swarm time for their image time
  std::uint64_t lidar_unsynced = 0;  // LiDAR periods skipped: no swarm time to read the slots in
  std::uint64_t publish_failures = 0;
  std::uint64_t targets_completed = 0;
  std::uint64_t targets_timed_out = 0;
  // Frame deadlines (two detector periods) that passed without a frame. Not a device error:
  // the camera session decides when silence means a stalled camera and reopens it
  // (camera.reopen_after_timeouts); the unit goes on with its other tasks meanwhile.
  std::uint64_t frame_timeouts = 0;
  std::uint64_t camera_reopens = 0;  // by the camera session after that many timeouts in a row
  std::uint64_t device_errors = 0;
  std::uint64_t recoveries = 0;
  std::uint64_t retargets = 0;         // target cycles changed by the base's assignment
  std::uint64_t unknown_assigned = 0;  // schedules naming a target the config has no colours for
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
  // `epochs` names each run (transport/epoch.hpp): the wall clock for `swarmloc unit`; the
  // simulator passes one counted source to a unit's every run, so a seeded run repeats.
  UnitRuntime(UnitConfig config, UnitDevices devices, transport::Transport& transport,
              hal::Clock& clock, LogSink log = stderr_sink(),
              transport::EpochSource epochs = transport::wall_clock_epochs());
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
  [[nodiscard]] TargetPhase phase() const noexcept { return cycle_.phase(); }
  [[nodiscard]] std::uint64_t epoch() const noexcept { return epoch_; }
  // The newest measurement this runtime published, if any (fault recovery watches it).
  [[nodiscard]] const std::optional<transport::Measurement>& last_measurement() const noexcept {
    return last_measurement_;
  }
  // The newest pose of this unit the base station published, if any.
  [[nodiscard]] const std::optional<transport::PoseEstimate>& last_pose() const noexcept {
    return pose_;
  }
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
  // The detectors weigh their particles on the pool's threads (the simulator's, which steps
  // one unit at a time); nullptr, the default, on the runtime's own thread. The same
  // detections either way.
  void set_detector_pool(parallel::Pool* pool);
  // The listener, so a restarted runtime (the harness's process restart) keeps reporting.
  [[nodiscard]] const std::function<void(const transport::Measurement&)>& measurement_listener()
      const {
    return listener_;
  }

 private:
  struct PendingImage {
    hal::TimePoint t;    // mid-exposure
    double bearing_rad;  // pixel bearing from p_c
    std::size_t target;
  };
  // The newest frame taken, to tell a frame handed out twice; the deadlines missed in a row.
  struct FrameWatch {
    bool any = false;
    std::uint32_t sequence = 0;
    hal::TimePoint stamp{};
    std::uint32_t timeouts_in_a_row = 0;
  };
  // What the log was last told about swarm time, and when it is to be reminded.
  struct SyncWatch {
    timesync::SyncState state = timesync::SyncState::waiting;
    hal::TimePoint next_reminder{}, synced_since{}, next_schedule_reminder{};
  };
  void transition(State to, std::string_view why);
  void log(LogLevel level, const std::string& line) const;
  hal::Status make_buffers();
  hal::Status make_detectors();
  hal::Status subscribe();
  hal::Status start_time_source();
  void device_error(const hal::Error& e, std::string_view what);
  hal::Status do_activate();
  // In error: a recovery attempt when due; returns when the unit wants stepping again.
  hal::TimePoint recover(hal::TimePoint now);
  hal::Result<hal::TimePoint> step_active(hal::TimePoint now);
  hal::Status sample_encoder(hal::TimePoint now);
  hal::Status sample_lidar(hal::TimePoint now);
  hal::Status process_frame(hal::TimePoint now);
  // The next frame, or nullopt: none by its deadline (counted), or one seen before.
  hal::Result<std::optional<hal::FrameView>> take_frame(hal::TimePoint now);
  // The detector and the controller on one image; the target cycle follows.
  hal::Status track(const vision::ImageView& image, hal::TimePoint t_image, hal::TimePoint now);
  void resolve_pending(hal::TimePoint now);
  // A pending image with its samples and swarm time as a message; whether it was published.
  bool publish(const PendingImage& p, double encoder_steps, double lidar_cm, double t_swarm);
  void next_target(bool completed);
  void apply_assignment(const std::vector<transport::ScheduleSlot>& slots);
  // Hands the controller the current target's pointing hint from the schedule (or none).
  void arm_search_hint();
  [[nodiscard]] bool synced(hal::TimePoint t) const;
  // The swarm-time source's turn: sends what is due, logs state changes; returns when next due.
  hal::TimePoint sync_step(hal::TimePoint now);
  void watch_sync(hal::TimePoint now);

  UnitConfig config_;
  UnitDevices devices_;
  transport::Transport& transport_;
  hal::Clock& clock_;
  LogSink log_;
  transport::EpochSource epochs_;
  State state_ = State::unconfigured;

  std::unique_ptr<Xl430HeadServo> head_;
  sensing::MeasurementBuffer encoder_;
  sensing::MeasurementBuffer lidar_;
  std::unique_ptr<control::ServoController> controller_;
  control::SlewGate slew_gate_;
  std::vector<std::unique_ptr<vision::ParticleDetector>> detectors_;
  parallel::Pool* detector_pool_ = nullptr;

  PeriodicTask encoder_task_, lidar_task_, frame_task_;
  TargetCycle cycle_;
  Recovery recovery_;
  std::deque<PendingImage> pending_;
  FrameWatch frames_;

  std::vector<transport::ScheduleSlot> slots_;
  std::optional<transport::PoseEstimate> pose_;
  std::unique_ptr<timesync::SwarmTime> time_;
  SyncWatch sync_;

  std::uint64_t epoch_ = 0;
  std::uint64_t seq_ = 0;
  std::optional<transport::Measurement> last_measurement_;
  RuntimeStats stats_;
  std::function<void(const transport::Measurement&)> listener_;
};

}  // namespace swarmloc::runtime
