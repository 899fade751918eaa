# Tests of the gaussian plugin through the loader (as the base station uses it), of the
# `swarmloc estimate` / `swarmloc calibrate` commands end to end, and the third-party example
# plugin (plugins/example/) built against the ABI header alone.

# "Install" the ABI header into a private include tree and build the example from that
# tree only: no swarmloc include directory, no swarmloc library, a C compiler.
set(_sdk ${CMAKE_CURRENT_BINARY_DIR}/sdk/include)
add_custom_command(
  OUTPUT ${_sdk}/swarmloc/estimator_abi.h
  COMMAND ${CMAKE_COMMAND} -E copy
          ${PROJECT_SOURCE_DIR}/plugins/include/swarmloc/estimator_abi.h
          ${_sdk}/swarmloc/estimator_abi.h
  DEPENDS ${PROJECT_SOURCE_DIR}/plugins/include/swarmloc/estimator_abi.h)
add_custom_target(swarmloc_example_sdk DEPENDS ${_sdk}/swarmloc/estimator_abi.h)
set(_example_dir ${CMAKE_CURRENT_BINARY_DIR}/third_party_plugins)
add_library(swarmloc_estimator_example MODULE
  ${PROJECT_SOURCE_DIR}/plugins/example/example_plugin.c)
add_dependencies(swarmloc_estimator_example swarmloc_example_sdk)
target_include_directories(swarmloc_estimator_example PRIVATE ${_sdk})
target_link_libraries(swarmloc_estimator_example PRIVATE m)
# C target: the project's warning set is C++-only, so the C equivalents are spelled here.
target_compile_options(swarmloc_estimator_example PRIVATE -std=c99 -Wall -Wextra -Wpedantic
                       $<$<BOOL:${SWARMLOC_WERROR}>:-Werror>)
target_link_options(swarmloc_estimator_example PRIVATE -Wl,--no-undefined)
set_target_properties(swarmloc_estimator_example PROPERTIES PREFIX "lib"
  C_VISIBILITY_PRESET hidden LIBRARY_OUTPUT_DIRECTORY ${_example_dir})

swarmloc_add_test(test_gaussian_plugin SOURCES test_gaussian_plugin.cpp
  LIBS swarmloc_plugin_host)
add_dependencies(test_gaussian_plugin swarmloc_estimator_gaussian swarmloc_estimator_example)
target_include_directories(test_gaussian_plugin PRIVATE ${PROJECT_SOURCE_DIR}/tests/core/estimation)
target_compile_definitions(test_gaussian_plugin PRIVATE
  SWARMLOC_PLUGIN_BUILD_DIR="${SWARMLOC_PLUGIN_BUILD_DIR}"
  SWARMLOC_EXAMPLE_PLUGIN_DIR="${_example_dir}")

if(TARGET swarmloc)
  swarmloc_add_test(test_cli_estimate SOURCES test_cli_estimate.cpp
    LIBS swarmloc_plugin_host)
  add_dependencies(test_cli_estimate swarmloc swarmloc_estimator_gaussian swarmloc_estimator_example)
  target_include_directories(test_cli_estimate PRIVATE ${PROJECT_SOURCE_DIR}/tests/core/estimation)
  target_compile_definitions(test_cli_estimate PRIVATE
    SWARMLOC_EXE="$<TARGET_FILE:swarmloc>"
    SWARMLOC_EXAMPLE_PLUGIN_DIR="${_example_dir}"
    SWARMLOC_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
endif()
