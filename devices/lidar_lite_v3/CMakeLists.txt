# LIDAR-Lite v3: the driver (src/) and its register-level simulated twin (sim/), two
# libraries. The driver links the HAL interfaces only, so it cannot know whether it talks to
# a unit or to the simulator; the simulator attaches to the HAL's mock I2C bus.
add_library(swarmloc_lidar_lite_v3 src/lidar_lite_v3.cpp)
target_include_directories(swarmloc_lidar_lite_v3 PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swarmloc_lidar_lite_v3 PUBLIC swarmloc_hal)
swarmloc_target(swarmloc_lidar_lite_v3)
target_link_libraries(swarmloc_devices INTERFACE swarmloc_lidar_lite_v3)

# The simulator shares the register map (registers.hpp) with the driver, nothing else.
add_library(swarmloc_lidar_lite_v3_sim sim/lidar_lite_v3_sim.cpp)
target_link_libraries(swarmloc_lidar_lite_v3_sim PUBLIC swarmloc_lidar_lite_v3 swarmloc_hal_mock)
swarmloc_target(swarmloc_lidar_lite_v3_sim)
