// The `faults:` list parser shared by the scenario loader and parse_faults (private header).
#pragma once

#include <yaml-cpp/yaml.h>

#include <vector>

#include "swarmloc/config/yaml_reader.hpp"
#include "swarmloc/sim/faults.hpp"

namespace swarmloc::sim::detail {

// `list` is the node under `faults:`; in time order (equal times as written). Throws
// config::ParseError "<file>:<line>: faults[i].<key>: why" (inside config::parse_document).
std::vector<FaultSpec> parse_fault_list(const config::Reader& reader, const YAML::Node& list);

}  // namespace swarmloc::sim::detail
