# swarmloc_base: the base station: measurement window with sequence accounting,
# the estimator plugin at a set rate, pose publication and the LiDAR schedule.
add_library(swarmloc_base src/config.cpp src/base_station.cpp src/assignment.cpp)
target_include_directories(swarmloc_base PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swarmloc_base
  PUBLIC swarmloc_hal swarmloc_transport swarmloc_timesync swarmloc_plugin_host swarmloc_estimation swarmloc_log swarmloc_config yaml-cpp nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt)
swarmloc_target(swarmloc_base)
target_link_libraries(swarmloc_core INTERFACE swarmloc_base)
