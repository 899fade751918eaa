# swarmloc_runtime: the per-unit pipeline: unit.yaml, endpoint strings,
# lifecycle, camera -> detector -> controller -> buffered LiDAR/encoder -> measurement -> publish.
add_library(swarmloc_runtime src/config.cpp src/unit_runtime.cpp src/target_cycle.cpp src/periodic_task.cpp
  src/recovery.cpp src/hardware.cpp)
target_include_directories(swarmloc_runtime PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swarmloc_runtime
  PUBLIC swarmloc_log swarmloc_hal swarmloc_control swarmloc_vision swarmloc_sensing swarmloc_transport swarmloc_timesync
         swarmloc_dynamixel swarmloc_lidar_lite_v3 swarmloc_camera swarmloc_config yaml-cpp
  PRIVATE fmt::fmt)
# hardware.cpp opens the Linux backends its endpoint strings name (i2c-dev, serial, GPIO, V4L2).
target_link_libraries(swarmloc_runtime PRIVATE swarmloc_hal_linux)
swarmloc_target(swarmloc_runtime)
target_link_libraries(swarmloc_core INTERFACE swarmloc_runtime)
