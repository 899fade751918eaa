# swarmloc_estimator: the plugin loader (dlopen by name), the C++ Estimator wrapper, the JSON
# problem/solution contract of `swarmloc estimate` (docs/estimation.md) and the config selection helper.
# swarmloc_estimator_abi: the C++ <-> C ABI struct conversions, small enough for plugins.

add_library(swarmloc_estimator_abi STATIC src/abi_convert.cpp)
target_include_directories(swarmloc_estimator_abi PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swarmloc_estimator_abi PUBLIC swarmloc_estimation PRIVATE fmt::fmt)
set_target_properties(swarmloc_estimator_abi PROPERTIES POSITION_INDEPENDENT_CODE ON)
swarmloc_target(swarmloc_estimator_abi)

add_library(swarmloc_estimator STATIC src/plugin.cpp src/elf_symbol.cpp src/problem_json.cpp
  src/config.cpp src/calibration_json.cpp)
target_link_libraries(swarmloc_estimator
  PUBLIC swarmloc_estimator_abi swarmloc_estimation nlohmann_json::nlohmann_json yaml-cpp
  PRIVATE fmt::fmt ${CMAKE_DL_LIBS})
target_compile_definitions(swarmloc_estimator PRIVATE
  SWARMLOC_PLUGIN_BUILD_DIR="${SWARMLOC_PLUGIN_BUILD_DIR}"
  SWARMLOC_PLUGIN_INSTALL_DIR="${SWARMLOC_PLUGIN_INSTALL_DIR}")
swarmloc_target(swarmloc_estimator)
target_link_libraries(swarmloc_core INTERFACE swarmloc_estimator)

# The plugin ABI is a plain C header, installed so third parties build against it alone.
install(FILES include/swarmloc/estimator/estimator_abi.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/swarmloc/estimator)
