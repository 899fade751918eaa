// Detector settings from the unit config:
//
//   landmark:
//     upper: {hue: [45, 80], saturation: [90, 255], value: [50, 255]}
//     lower: {hue: [170, 8], saturation: [110, 255], value: [50, 255]}   # hue wraps
//     detector: {particles: 4000, seed: 1, detect_spread_px: 25, ...}     # optional
//
// Every key is optional (thesis defaults); a present key with a bad value is an error naming it.
#pragma once

#include <yaml-cpp/yaml.h>

#include "swarmloc/hal/result.hpp"
#include "swarmloc/vision/particle_detector.hpp"

namespace swarmloc::vision {

[[nodiscard]] hal::Result<ParticleDetectorConfig> particle_detector_config_from_yaml(
    const YAML::Node& landmark);
[[nodiscard]] hal::Result<LandmarkColours> landmark_colours_from_yaml(const YAML::Node& landmark);

}  // namespace swarmloc::vision
