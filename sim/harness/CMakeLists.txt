# swarmloc_harness: every World unit's simulated devices behind the HAL mocks with the real
# drivers, detector, controller, runtime, transport and base station on top, and the runners
# of the thesis experiments.
add_library(swarmloc_harness src/sim_devices.cpp src/bench.cpp src/harness.cpp src/experiments.cpp
  src/fault_injector.cpp src/scoring.cpp src/replay.cpp)
target_include_directories(swarmloc_harness PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swarmloc_harness
  PUBLIC swarmloc_runtime swarmloc_base swarmloc_record swarmloc_sim swarmloc_dynamixel swarmloc_lidar_lite_v3 swarmloc_camera_sim
         swarmloc_transport swarmloc_hal Threads::Threads
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json swarmloc_accuracy)
# The simulated devices behind the HAL mocks (sim_devices.hpp exposes them).
target_link_libraries(swarmloc_harness
  PUBLIC swarmloc_dynamixel_sim swarmloc_lidar_lite_v3_sim swarmloc_hal_mock)
swarmloc_target(swarmloc_harness)
target_link_libraries(swarmloc_core INTERFACE swarmloc_harness)
