// The sections of the sensor model files, shared by the single-model files and the unit
// characterization file (which nests them under `lidar:` and `angle:`). Read with
// swarmloc_config's reader: a mistake throws config::ParseError naming the file, the line and
// the key path ("unit.yaml:3: lidar.k: missing"); parse_document turns it into an error.
#pragma once

#include <string_view>

#include "swarmloc/config/yaml_reader.hpp"
#include "swarmloc/sensing/angular_sigma.hpp"
#include "swarmloc/sensing/lidar_model.hpp"

namespace swarmloc::sensing {

// `s[key]`: a non-empty list of [x, y] with y > 0, x increasing; `shape` names the pair.
[[nodiscard]] InterpolatedTable read_table(const config::Section& s, std::string_view key,
                                           std::string_view shape);

[[nodiscard]] LidarModel read_lidar_model(const config::Section& s);
[[nodiscard]] AngularSigmaModel read_angular_sigma(const config::Section& s);

}  // namespace swarmloc::sensing
