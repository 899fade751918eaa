# The `swarmloc` executable: one subcommand per apps/cmd_<name>.cpp file, each defining
# `void register_<name>(CLI::App& root)`; commands.cpp lists them (add a subcommand there).
set(_cmd_sources
  cmd_accuracy.cpp
  cmd_base.cpp
  cmd_calibrate.cpp
  cmd_camera.cpp
  cmd_detect.cpp
  cmd_devices.cpp
  cmd_dxl.cpp
  cmd_dxl_sim.cpp
  cmd_estimate.cpp
  cmd_lidar.cpp
  cmd_sim.cpp
  cmd_unit.cpp)

add_executable(swarmloc main.cpp cli.cpp commands.cpp ${_cmd_sources})
# Shared by several subcommands: `unit --check`, and the camera tools' sources (sim: among them).
target_sources(swarmloc PRIVATE unit_check.cpp camera_source.cpp)
target_include_directories(swarmloc PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(swarmloc PRIVATE swarmloc_hal swarmloc_hal_linux swarmloc_hal_mock
                      swarmloc_devices swarmloc_dynamixel_sim swarmloc_lidar_lite_v3_sim
                      swarmloc_core CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)
target_compile_definitions(swarmloc PRIVATE
  SWARMLOC_VERSION="${PROJECT_VERSION}"
  SWARMLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
swarmloc_target(swarmloc)
set_target_properties(swarmloc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
install(TARGETS swarmloc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
