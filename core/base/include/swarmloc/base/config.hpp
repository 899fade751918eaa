// base.yaml: what the base station runs with. The keys, their defaults and ranges are in
// docs/runtime.md ("base.yaml"); configs/base.yaml is a complete example. Every error names
// the file, the line and the key ("base.yaml:4: rate_hz: must be in (0, 100]").
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "swarmloc/base/assignment.hpp"
#include "swarmloc/geometry/gaussian.hpp"
#include "swarmloc/hal/result.hpp"
#include "swarmloc/plugin_host/config.hpp"
#include "swarmloc/timesync/swarm_time.hpp"
#include "swarmloc/transport/config.hpp"

namespace swarmloc::base {

struct BaseUnit {
  std::string id;
  std::optional<geometry::PoseGaussian> pose;  // known (anchor) units
  std::vector<std::string> targets;            // whom its LiDAR may point at (schedule);
                                               // with assignment: whom it can detect
};

struct BaseConfig {
  std::string swarm = "default";
  std::filesystem::path source;
  transport::TransportConfig transport;  // transport/config.hpp, shared with unit.yaml
  plugin_host::EstimatorSelection estimator;
  double rate_hz = 1.0;
  double window_s = 60.0;
  std::size_t max_measurements = 20000;
  // A measurement stamped further ahead of the base's swarm time is rejected (a unit's clock
  // gone wrong, or a forged time that would keep the window from ever ageing out).
  double max_future_s = 1.0;
  // Target ids that are neither a unit nor one of `landmarks` become landmarks to locate, at
  // most this many at a time in the window: more are dropped and counted (unknown_target), so
  // made-up ids cannot grow every solve without bound.
  std::size_t max_new_landmarks = 16;
  bool schedule_enabled = true;
  double slot_s = 0.5;
  int horizon_slots = 8;
  AssignmentConfig assignment;
  timesync::TimeSource time_source = timesync::TimeSource::in_band;  // time.source
  double time_max_error_ms = 50.0;  // system: warn while the kernel's maxerror is larger
  std::vector<BaseUnit> units;
  std::vector<std::string> landmarks;

  [[nodiscard]] hal::Status validate() const;
};

hal::Result<BaseConfig> parse_base_config(std::string_view yaml_text, std::string_view source);
hal::Result<BaseConfig> load_base_config(const std::filesystem::path& file);

// The config as a base.yaml document in JSON (YAML's flow form, so parse_base_config reads it
// back), without `transport` and `time` (where the base ran, not what it computed): the header
// of a base station's log, from which `swarmloc replay` rebuilds the base. A known unit's
// covariance is written as its diagonal, as base.yaml has it.
[[nodiscard]] nlohmann::json base_config_json(const BaseConfig& config);

}  // namespace swarmloc::base
