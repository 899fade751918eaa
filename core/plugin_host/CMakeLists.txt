# swarmloc_plugin_host: the plugin loader (dlopen by name), the C++ Estimator wrapper, the JSON
# problem/solution contract of `swarmloc estimate` (docs/estimation.md) and the config selection helper.
# swarmloc_estimator_abi: the C++ <-> C ABI struct conversions, small enough for plugins.

add_library(swarmloc_estimator_abi STATIC src/abi_convert.cpp)
target_include_directories(swarmloc_estimator_abi PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swarmloc_estimator_abi PUBLIC swarmloc_estimator_abi_h swarmloc_estimation PRIVATE fmt::fmt)
set_target_properties(swarmloc_estimator_abi PROPERTIES POSITION_INDEPENDENT_CODE ON)
swarmloc_target(swarmloc_estimator_abi)

add_library(swarmloc_plugin_host STATIC src/plugin.cpp src/elf_symbol.cpp src/problem_json.cpp
  src/config.cpp src/calibration_json.cpp)
target_link_libraries(swarmloc_plugin_host
  PUBLIC swarmloc_estimator_abi swarmloc_estimation nlohmann_json::nlohmann_json yaml-cpp
  PRIVATE swarmloc_config fmt::fmt ${CMAKE_DL_LIBS})
target_compile_definitions(swarmloc_plugin_host PRIVATE
  SWARMLOC_PLUGIN_BUILD_DIR="${SWARMLOC_PLUGIN_BUILD_DIR}"
  SWARMLOC_PLUGIN_INSTALL_DIR="${SWARMLOC_PLUGIN_INSTALL_DIR}")
swarmloc_target(swarmloc_plugin_host)
target_link_libraries(swarmloc_core INTERFACE swarmloc_plugin_host)

