# Estimator plugins: each folder builds one shared library
# libswarmloc_estimator_<name>.so into ${SWARMLOC_PLUGIN_BUILD_DIR}. common/ (no CMakeLists)
# holds the C ABI shim every plugin includes; example/ the third-party C example the tests
# build against the ABI header alone (tests/plugins/gaussian).
set(SWARMLOC_PLUGIN_COMMON_DIR ${CMAKE_CURRENT_SOURCE_DIR}/common)

# swarmloc_add_plugin(<name> SOURCES ... [LIBS ...]): the MODULE library
# libswarmloc_estimator_<name>.so, hidden visibility (only the info symbol and the C entry
# point are exported), common/abi_shim.hpp on the include path,
# no undefined symbols, built into the plugin build dir and installed to the plugin dir.
function(swarmloc_add_plugin name)
  cmake_parse_arguments(P "" "" "SOURCES;LIBS" ${ARGN})
  set(target swarmloc_estimator_${name})
  add_library(${target} MODULE ${P_SOURCES})
  target_link_libraries(${target} PRIVATE ${P_LIBS})
  target_include_directories(${target} PRIVATE ${SWARMLOC_PLUGIN_COMMON_DIR})
  set_target_properties(${target} PROPERTIES
    PREFIX "lib"
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${SWARMLOC_PLUGIN_BUILD_DIR})
  target_link_options(${target} PRIVATE -Wl,--no-undefined)
  swarmloc_target(${target})
  install(TARGETS ${target} LIBRARY DESTINATION ${SWARMLOC_PLUGIN_INSTALL_DIR})
endfunction()

# One folder per plugin; a new plugin adds its folder here.
add_subdirectory(gaussian)
add_subdirectory(joint)
add_subdirectory(smoother)
add_subdirectory(tracker)

# The estimator plugin ABI: one plain C header (include/swarmloc/estimator_abi.h), all a plugin
# needs; installed so third parties build against it alone.
add_library(swarmloc_estimator_abi_h INTERFACE)
target_include_directories(swarmloc_estimator_abi_h INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
install(FILES include/swarmloc/estimator_abi.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/swarmloc)
