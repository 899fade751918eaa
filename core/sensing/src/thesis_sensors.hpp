// The thesis unit files (configs/sensors/thesis-*.yaml), embedded by CMake into the generated
// thesis_sensors.cpp so that no run needs to find them on disk.
#pragma once

#include <array>
#include <string_view>

namespace swarmloc::sensing::detail {

struct EmbeddedSensorFile {
  std::string_view unit;  // "S1"
  std::string_view path;  // as errors name it: the file in the repository
  std::string_view yaml;  // its text
};

extern const std::array<EmbeddedSensorFile, 2> kThesisSensorFiles;

}  // namespace swarmloc::sensing::detail
