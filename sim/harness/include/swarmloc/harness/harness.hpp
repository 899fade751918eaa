// The whole swarm on simulated hardware: for each World unit its simulated devices
// (sim_devices.hpp) with the REAL drivers, detector, servo controller and unit runtime on top,
// an in-process transport bus, and the base station with its estimator plugin. Simulated time
// runs as fast as the CPU allows (or paced to the wall clock with `realtime`).
//
// Separate machines (HarnessOptions::deployment): the world's ManualClock is the base's clock;
// each unit keeps its own clock, hours off and ppm fast or slow, that its device I/O advances;
// the bus delays every message by the modelled network. So the whole swarm-time path (time
// requests, offset and drift fits, conversions at publish and on schedule slots) runs in every
// scenario, and nothing the units and the base would not share on robots is shared here.
//
// Scenario runners reproduce the thesis experiments through that stack and fill a
// sim::Report: stationary_grid (§5.1), tracking (§5.2), inter_calibration (§5.3), network
// (Fig. 3.1) and swarm.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "swarmloc/base/base_station.hpp"
#include "swarmloc/harness/fault_injector.hpp"
#include "swarmloc/harness/sim_devices.hpp"
#include "swarmloc/record/log.hpp"
#include "swarmloc/record/recording_transport.hpp"
#include "swarmloc/runtime/unit_runtime.hpp"
#include "swarmloc/sim/report.hpp"
#include "swarmloc/sim/scenario.hpp"
#include "swarmloc/sim/world.hpp"
#include "swarmloc/transport/epoch.hpp"
#include "swarmloc/transport/in_process.hpp"

namespace swarmloc::harness {

class Harness;

struct UnitPlan {
  std::string id;
  std::vector<std::string> targets;  // unit or landmark ids, in visiting order
  int readings_per_target = 10;
  bool require_schedule = true;
};

// What every simulated run of the stack is told, one Harness's and a whole scenario run's
// alike (RunOptions adds how a scenario is run, HarnessOptions how one world is built).
struct StackOptions {
  // The base's estimator and its params (JSON). HarnessOptions: the plugin opened;
  // RunOptions: empty = the scenario's `estimator:` (else gaussian), see resolve_estimator.
  std::string plugin;
  std::string plugin_params;
  bool realtime = false;
  // Each unit's camera.latency_ms is its camera's true stamp delay (exposure/2 + latency), as
  // if it had run `swarmloc camera latency`; false leaves it absent: the runtime believes the
  // driver's start-of-exposure flag, as every unit did before that calibration existed.
  bool camera_latency_calibrated = true;
  runtime::LogSink log = runtime::null_sink();
  // Injected at their world times while run_until steps (fault_injector.hpp); every fault
  // must name a planned unit. RunOptions: on top of the scenario's `faults:`.
  std::vector<sim::FaultSpec> faults;
};

// The seed and window are the run's own here (a scenario run may leave both to the scenario
// and the experiment: RunOptions).
struct HarnessOptions : StackOptions {
  HarnessOptions() {
    plugin = "gaussian";
    plugin_params = "{}";
  }
  std::uint64_t seed = 1;
  // Threads that paint each frame's rows and weigh each detector's particles, the stepping
  // thread among them (1: that one alone). The units are still stepped one at a time, so the
  // run is the same for any count.
  int threads = 1;
  double exposure_ms = 10.0;
  double target_timeout_s = 20.0;
  // The base's sliding window (BaseConfig::window_s). The static experiments choose their own
  // measurement sets, so their window is unbounded; a moving swarm needs a short one, or
  // measurements of where a unit was spoil where it is.
  double window_s = 1e6;
  // The base re-chooses targets from its estimates (the moving swarm); plans then list every
  // target a unit can detect, in order of preference (the first ones are the initial plan).
  base::AssignmentConfig assignment;
  // Clocks and network of separate machines (scenario `deployment:`); ideal() = one clock.
  sim::DeploymentSpec deployment;
  // The base station's log (record/log.hpp): when set, create() writes its header (the base's
  // config and estimator, `record_header`'s fields, the world's start) and the base runs on a
  // RecordingTransport. The runner adds the truth records.
  std::shared_ptr<record::LogWriter> record;
  nlohmann::json record_header = nlohmann::json::object();
  // Called on the run's thread after every step of run_until (units and base stepped, before
  // the clock moves on): `swarmloc sim --view` reads the base station and the runtimes here.
  std::function<void(Harness&)> on_step;
};

// The true poses of every unit and standalone landmark, at the world's view instant.
[[nodiscard]] record::Truth truth_of(const sim::World& world);

// A unit's clock against the world's (the base's): local = w + offset + drift·(w − w0).
struct ClockModel {
  hal::TimePoint w0{};
  hal::Duration offset{};
  double drift = 0.0;  // rate error, e.g. 50e-6
  [[nodiscard]] hal::TimePoint local_of(hal::TimePoint world) const;
  // The earliest world time whose local time is at or after `local` (so stepping a unit at
  // world_of(t) never finds its clock short of t).
  [[nodiscard]] hal::TimePoint world_of(hal::TimePoint local) const;
};

// The error of each synced unit's swarm-time estimate against the truth, sampled once a
// simulated second: seconds (estimate − truth).
struct SyncErrors {
  std::vector<double> all;
  std::map<std::string, std::vector<double>> per_unit;
};

// The unit.yaml a world unit would have: its characterization (LiDAR model and σ tables from
// its noise preset, the zero step), the targets' colour models from their looks.
runtime::UnitConfig unit_config_for(const sim::World& world, const sim::UnitSpec& unit,
                                    const UnitPlan& plan, const HarnessOptions& options);
// The colour box the detector uses for a landmark colour (hue ±5, a saturation/value floor).
vision::HsvRange colour_range(const sim::Hsv& c);

class Harness {
 public:
  // Builds devices and runtimes for the planned units (others stay passive landmarks).
  static hal::Result<std::unique_ptr<Harness>> create(sim::World& world,
                                                      std::vector<UnitPlan> plans,
                                                      HarnessOptions options);
  ~Harness();

  // configure + activate every runtime, start the base station.
  hal::Status start();
  // Steps units and the base until `done()` is true or `max` simulated time has passed.
  // Returns whether `done()` became true.
  hal::Result<bool> run_until(const std::function<bool()>& done, hal::Duration max);

  // A paused unit is not stepped (its operator has it wait: the §5.1 procedure takes K
  // readings per landmark position, then the landmark is moved). Resuming restarts its cycle.
  void set_paused(std::string_view id, bool paused);
  // A unit process killed and started again, in-process: its runtime is destroyed (pending
  // images and queued messages die with it) and a new one configured and activated on the
  // same devices with a fresh transport endpoint; it publishes under a new epoch.
  hal::Status restart_unit(std::string_view id);
  // What every scheduled fault did so far (empty without faults).
  [[nodiscard]] const std::vector<FaultRecord>& fault_records() const;

  [[nodiscard]] sim::World& world() { return world_; }
  [[nodiscard]] base::BaseStation& base() { return *base_; }
  [[nodiscard]] runtime::UnitRuntime& runtime(std::string_view id);
  [[nodiscard]] SimUnitDevices& devices(std::string_view id);
  [[nodiscard]] std::vector<std::string> unit_ids() const;
  // Every runtime's RuntimeStats summed, over the runtimes alive now (a restarted unit's count
  // from its restart). Searches, hints and visits are logged at info when the harness ends.
  [[nodiscard]] runtime::RuntimeStats runtime_totals() const;
  // Swarm time against the truth (what the simulator alone can know).
  [[nodiscard]] const SyncErrors& sync_errors() const { return sync_errors_; }
  [[nodiscard]] const ClockModel& clock_model(std::string_view id) const;
  [[nodiscard]] std::uint64_t retransmitted() const { return bus_->retransmitted(); }

 private:
  struct Unit;
  Harness(sim::World& world, HarnessOptions options);
  void sample_sync_errors();
  // Runs `work` on the unit's clock, brought up to the world clock, with the world seen at it.
  hal::Status in_unit_time(Unit& u, const std::function<hal::Status()>& work);
  sim::World& world_;
  HarnessOptions options_;
  // The frame and detector threads (HarnessOptions::threads > 1); outlives the units.
  std::unique_ptr<parallel::Pool> pool_;
  std::shared_ptr<transport::InProcessBus> bus_;
  std::vector<std::unique_ptr<Unit>> units_;
  std::unique_ptr<transport::InProcessEndpoint> base_endpoint_;
  std::unique_ptr<record::RecordingTransport> recording_;  // over base_endpoint_, when recording
  std::unique_ptr<base::BaseStation> base_;
  // Every run's epoch, the base's and each unit's (a restarted one's too): counted, so a
  // seeded simulation repeats exactly.
  transport::EpochSource epochs_ = transport::counted_epochs();
  std::unique_ptr<FaultInjector> faults_;
  SyncErrors sync_errors_;
  hal::TimePoint next_sync_sample_{};
};

struct RunOptions : StackOptions {
  std::optional<std::uint64_t> seed;  // overrides the scenario's
  // Smoke tests: keep every n-th grid position / trial / speed, and cap measurement counts.
  int subsample = 1;
  int max_measurements = 0;  // 0 = as the scenario says
  int threads = 0;           // 0 = hardware concurrency
  // The base's sliding window in s; 0 = the experiment's own (unbounded for the static
  // experiments, kSwarmWindowS for the moving swarm).
  double window_s = 0;
  std::function<void(double fraction, const std::string& what)> progress;
  // Overrides the scenario's `deployment:` (swarmloc sim --deployment ideal).
  std::optional<sim::DeploymentSpec> deployment;
  // Writes the base station's log here (network and swarm experiments: the runs of one base
  // station's loop; the others are batches of independent trials). Empty: none.
  std::filesystem::path record;
  // HarnessOptions::on_step of the network and swarm experiments (one base station's loop);
  // the batches of independent trials never call it.
  std::function<void(Harness&)> on_step;
};

struct RunSummary {
  double simulated_s = 0;
  std::uint64_t measurements = 0;
  std::uint64_t frames = 0;
  std::uint64_t duplicates = 0;
  std::uint64_t missing = 0;
  std::vector<FaultRecord> faults;  // every injected fault and its recovery
  // Swarm time: each synced unit's error against the truth, once a simulated second (s), the
  // readings dropped for want of it, and the deliveries the network model retransmitted.
  std::vector<double> sync_errors_s;
  std::uint64_t measurements_unsynced = 0;
  std::uint64_t retransmitted = 0;
};

// A swarm unit at 100 mm/s moves 1 m in 10 s: a window of that length keeps the measurements
// of where it is now, and still holds a full round of each unit's three targets.
inline constexpr double kSwarmWindowS = 10.0;
// A swarm unit gives up on an assigned target it cannot find after one full search sweep and
// a bit (8 steps of ≈ 1 s): the base reassigns every few seconds anyway.
inline constexpr double kSwarmTargetTimeoutS = 12.0;

// The estimator a run uses: the command line's over the scenario's over gaussian.
sim::EstimatorChoice resolve_estimator(const sim::Scenario& scenario, const RunOptions& options);

// Runs the scenario's experiment through the full stack and fills `report`.
hal::Result<RunSummary> run_scenario(const sim::Scenario& scenario, const RunOptions& options,
                                     sim::Report& report);

}  // namespace swarmloc::harness
