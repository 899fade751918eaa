# swarmloc_sim: the simulated world (units, robots, landmarks, floor, simulated time), the
# geometry queries the device simulators need (LiDAR beam cast, camera render), the thesis
# noise (from the sensor characterizations of core/sensing), scenario files and the report
# writer. The render paints with vision's primitives (vision/paint.hpp).
add_library(swarmloc_sim
  src/noise.cpp
  src/path.cpp
  src/world.cpp
  src/render.cpp
  src/scenario.cpp
  src/faults.cpp
  src/report.cpp
  src/report_figures.cpp)
target_include_directories(swarmloc_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swarmloc_sim
  PUBLIC swarmloc_hal swarmloc_sensing swarmloc_geometry swarmloc_parallel nlohmann_json::nlohmann_json  # report.hpp's metrics are JSON values
  PRIVATE swarmloc_config swarmloc_dynamixel swarmloc_jsonfmt swarmloc_plugin_host swarmloc_vision swarmloc_plot yaml-cpp fmt::fmt)
swarmloc_target(swarmloc_sim)
target_link_libraries(swarmloc_core INTERFACE swarmloc_sim)
