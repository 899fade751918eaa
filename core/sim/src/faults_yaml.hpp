// The `faults:` list parser shared by the scenario loader and parse_faults (private header).
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "swarmloc/sim/faults.hpp"

namespace swarmloc::sim::detail {

// `list` is the node under `faults:`; errors read "<file>:<line>: faults[i].<key>: why".
hal::Result<std::vector<FaultSpec>> parse_fault_list(const YAML::Node& list, const std::string& file);

}  // namespace swarmloc::sim::detail
