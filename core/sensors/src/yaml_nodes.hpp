// The node-level parsers behind the sensor model files, shared by the single-model files and
// the unit characterization file (which nests them under `lidar:` and `angle:`). Errors name
// `source` (the file) and the key, `prefix` included ("lidar." inside a characterization).
#pragma once

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <string>

#include "swarmloc/sensors/angular_sigma.hpp"
#include "swarmloc/sensors/lidar_model.hpp"

namespace swarmloc::sensors {

// The document in `text`; "<source>: not valid YAML: ..." when it does not parse.
[[nodiscard]] hal::Result<YAML::Node> parse_yaml(const std::string& text,
                                                 const std::string& source);
// The whole file; "cannot open <what> '<path>'" with errno when it cannot be read.
[[nodiscard]] hal::Result<std::string> read_text_file(const std::filesystem::path& path,
                                                      const std::string& what);

[[nodiscard]] hal::Result<LidarModel> lidar_model_from_node(const YAML::Node& node,
                                                            const std::string& source,
                                                            const std::string& prefix);
[[nodiscard]] hal::Result<AngularSigmaModel> angular_sigma_from_node(const YAML::Node& node,
                                                                     const std::string& source,
                                                                     const std::string& prefix);

}  // namespace swarmloc::sensors
