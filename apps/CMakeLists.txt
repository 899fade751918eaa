# The `swarmloc` executable: one subcommand per apps/cmd_<name>.cpp file, each defining
# `void register_<name>(CLI::App& root)`. The registration list is generated from the file
# names so adding a subcommand touches no shared file.
file(GLOB _cmd_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
list(SORT _cmd_sources)
set(_decls "")
set(_calls "")
foreach(src IN LISTS _cmd_sources)
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "^cmd_" "" name ${stem})
  string(APPEND _decls "void register_${name}(CLI::App& root);\n")
  string(APPEND _calls "  register_${name}(root);\n")
endforeach()
configure_file(commands.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/commands.cpp @ONLY)

add_executable(swarmloc main.cpp cli.cpp ${_cmd_sources} ${CMAKE_CURRENT_BINARY_DIR}/commands.cpp)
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
