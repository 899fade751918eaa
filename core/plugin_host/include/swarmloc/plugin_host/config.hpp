// Estimator selection from configuration: the base-station YAML
//   estimator:
//     plugin: gaussian
//     params: {refine_within_wave: true}
// and the command line (--plugin NAME overrides the config's plugin, --params JSON its
// params). Errors name the file and key ("base.yaml: estimator.plugin: must be a string").
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include <yaml-cpp/yaml.h>

#include "swarmloc/hal/result.hpp"

namespace swarmloc::plugin_host {

inline constexpr std::string_view kDefaultPlugin = "gaussian";

struct EstimatorSelection {
  std::string plugin{kDefaultPlugin};
  std::string params_json = "{}";  // always a JSON object
};

// Reads root["estimator"] of a config document; an absent `estimator` key selects the default
// plugin with no params. `source` names the document in errors (a file name).
[[nodiscard]] hal::Result<EstimatorSelection> estimator_selection_from_yaml(
    const YAML::Node& root, std::string_view source);
[[nodiscard]] hal::Result<EstimatorSelection> estimator_selection_from_yaml_file(
    const std::filesystem::path& file);

// Applies command-line overrides: a non-empty plugin replaces the config's; params (if given)
// must be a JSON object and replace the config's params.
[[nodiscard]] hal::Result<EstimatorSelection> override_selection(
    EstimatorSelection base, std::optional<std::string> plugin,
    std::optional<std::string> params_json);

// A YAML node as JSON text (plain scalars typed as YAML 1.2 core: null, bool, int, float,
// else string; quoted scalars stay strings).
[[nodiscard]] std::string yaml_to_json(const YAML::Node& node);

}  // namespace swarmloc::plugin_host
