// Scenario files (scenarios/*.yaml, documented in docs/simulator.md): the world, its units,
// landmarks and robots, trials that re-pose the units, and the experiment to run. The
// loader checks every key and names the file, line and key of anything wrong.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "swarmloc/hal/result.hpp"
#include "swarmloc/sim/faults.hpp"
#include "swarmloc/sim/world.hpp"

namespace swarmloc::sim {

struct Trial {
  std::string name;
  std::map<std::string, geometry::Pose2> poses;  // calibrated poses (simulator truth), per unit
  std::map<std::string, geometry::Pose2>
      approx_poses;  // what a person would read off the tiles (Table 5.1)
};

struct RobotSpec {
  std::string id;
  std::string carries;  // a landmark or unit id
  std::vector<Eigen::Vector2d> waypoints;
  SpeedProfile profile;
  Eigen::Vector2d mount_mm = kRobotMountMm;
};

enum class ExperimentKind { stationary_grid, tracking, inter_calibration, network, swarm };
std::string_view to_string(ExperimentKind k) noexcept;

struct Experiment {
  ExperimentKind kind = ExperimentKind::network;
  // stationary_grid (§5.1.1): the landmark visits x0 + i·dx, y0 + j·dy
  std::string landmark;
  double x0 = 0, dx = 609.6, y0 = 0, dy = 609.6;
  int nx = 0, ny = 0;
  int measurements_per_position = 10;
  double max_range_mm = 8000;
  // tracking (§5.2): the robot's speed in each run
  std::string robot;
  std::vector<double> speeds_mm_s;
  double sample_hz = 20;  // LiDAR rate used in the thesis (§3.2.2)
  // inter_calibration (§5.3): unknown unit measured against a known one, N measurements each
  std::string known, unknown;
  std::vector<int> measurement_counts;
  // network / swarm
  int rounds = 1;
  double duration_s = 0;
};

struct SwarmSpec {  // `swarm:` generates moving units instead of listing them
  int count = 0;
  int known = 0;
  double x_min = 0, y_min = 0, x_max = 0, y_max = 0;
  double speed_mm_s = 100;
  int waypoints = 6;
  std::uint64_t seed = 1;
};

// `deployment:` the units and the base are separate machines (docs/simulator.md): each unit's
// monotonic clock starts at its own offset from the base's (drawn uniformly in ±clock_offset_s)
// and runs fast or slow by its own rate error (uniformly in ±clock_drift_ppm); every message
// takes latency ± jitter one way, and a fraction `loss` of them a TCP retransmission (200 ms)
// more. The defaults are a LAN of separately booted computers; `deployment: ideal` is the
// test rig (one clock, no latency), for comparison only.
struct DeploymentSpec {
  double clock_offset_s = 6 * 3600.0;
  double clock_drift_ppm = 50.0;
  double latency_ms = 3.0;
  double jitter_ms = 2.0;
  double loss = 0.002;
  static DeploymentSpec ideal() { return {0, 0, 0, 0, 0}; }
  [[nodiscard]] bool is_ideal() const {
    return clock_offset_s == 0 && clock_drift_ppm == 0 && latency_ms == 0 && jitter_ms == 0 &&
           loss == 0;
  }
};

// `estimator: {plugin: NAME, params: {...}}`: the base station's estimator for this scenario
// (`swarmloc sim --plugin` overrides it). params is kept as JSON text; the plugin checks it
// when the harness opens it.
struct EstimatorChoice {
  std::string plugin;
  std::string params_json = "{}";
};

struct Scenario {
  std::string name;
  std::string description;
  std::filesystem::path file;
  std::uint64_t seed = 1;
  Room room;
  CameraModel camera;
  std::vector<UnitSpec> units;
  std::vector<LandmarkSpec> landmarks;
  std::vector<RobotSpec> robots;
  std::vector<Trial> trials;
  std::optional<SwarmSpec> swarm;
  std::optional<EstimatorChoice> estimator;
  std::vector<FaultSpec> faults;  // injected at their times (faults.hpp)
  DeploymentSpec deployment;
  Experiment experiment;

  // A world at trial `trial` (index into trials; ignored when there are none).
  [[nodiscard]] hal::Result<World> build_world(
      std::size_t trial = 0, std::optional<double> robot_speed_mm_s = std::nullopt) const;
};

hal::Result<Scenario> load_scenario(const std::filesystem::path& file);
hal::Result<Scenario> parse_scenario(std::string_view yaml_text,
                                     const std::filesystem::path& name_for_errors);
// NAME (looked up as <dir>/NAME.yaml in `search_dirs`) or a path to a file.
hal::Result<Scenario> find_scenario(std::string_view name_or_file,
                                    const std::vector<std::filesystem::path>& search_dirs);

}  // namespace swarmloc::sim
