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
  cmd_replay.cpp
  cmd_sim.cpp
  cmd_unit.cpp)

# The commit the binary is built from, for report.json's provenance: read at configure time,
# and CMake re-configures when the checkout's HEAD moves (a commit, a checkout), so it stays
# true without a rebuild of anything but build_info.cpp.
set(SWARMLOC_GIT_COMMIT unknown)
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} -C ${PROJECT_SOURCE_DIR} rev-parse HEAD
                  OUTPUT_VARIABLE _head OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE _head_rc ERROR_QUIET)
  if(_head_rc EQUAL 0 AND _head MATCHES "^[0-9a-f]+$")
    set(SWARMLOC_GIT_COMMIT ${_head})
    execute_process(COMMAND ${GIT_EXECUTABLE} -C ${PROJECT_SOURCE_DIR} diff-index --quiet HEAD --
                    RESULT_VARIABLE _dirty ERROR_QUIET)
    if(NOT _dirty EQUAL 0)
      string(APPEND SWARMLOC_GIT_COMMIT "-dirty")
    endif()
    execute_process(COMMAND ${GIT_EXECUTABLE} -C ${PROJECT_SOURCE_DIR} rev-parse --absolute-git-dir
                    OUTPUT_VARIABLE _git_dir OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(EXISTS "${_git_dir}/logs/HEAD")
      set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_git_dir}/logs/HEAD")
    endif()
  endif()
endif()
configure_file(build_info.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp @ONLY)

add_executable(swarmloc main.cpp cli.cpp commands.cpp unit_devices.cpp ${_cmd_sources}
               ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp)
# Shared by several subcommands: `unit --check`, and the camera tools' sources (sim: among them).
target_sources(swarmloc PRIVATE unit_check.cpp camera_source.cpp)
# base, sim and replay: --view (core/view).
target_sources(swarmloc PRIVATE view_cli.cpp)
target_include_directories(swarmloc PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(swarmloc PRIVATE swarmloc_hal swarmloc_hal_linux swarmloc_hal_mock
                      swarmloc_devices swarmloc_dynamixel_sim swarmloc_lidar_lite_v3_sim
                      swarmloc_core swarmloc_jsonfmt CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)
target_compile_definitions(swarmloc PRIVATE
  SWARMLOC_VERSION="${PROJECT_VERSION}"
  SWARMLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
swarmloc_target(swarmloc)
# The optimization level of the `swarmloc` sources themselves, after the build type's: -O0 in
# the sanitizer builds (CMakePresets.json). These files are thin (parse, wire, run: the work is
# in the libraries, which keep the build type's level), but each includes CLI11, whose
# header-only validators and formatters cost every file 9 CPU-s of codegen at -O1 under ASan
# against about 3 at -O0. Empty: the build type's level.
set(SWARMLOC_APPS_OPTIMIZE "" CACHE STRING "Optimization flag for the swarmloc executable's own sources (e.g. -O0); empty = the build type's")
target_compile_options(swarmloc PRIVATE ${SWARMLOC_APPS_OPTIMIZE})
set_target_properties(swarmloc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
install(TARGETS swarmloc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
