# LIDAR-Lite v3: the driver (src/) and its register-level simulated twin (sim/), one library;
# the simulator needs only the HAL mocks, so the real driver never knows which it talks to.
add_library(swarmloc_lidar_lite_v3
  src/lidar_lite_v3.cpp
  sim/lidar_lite_v3_sim.cpp)
target_include_directories(swarmloc_lidar_lite_v3 PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swarmloc_lidar_lite_v3 PUBLIC swarmloc_hal)
swarmloc_target(swarmloc_lidar_lite_v3)
target_link_libraries(swarmloc_devices INTERFACE swarmloc_lidar_lite_v3)
