# Loader test plugins: built in this test's build folder, never installed.
set(_test_plugin_dir ${CMAKE_CURRENT_BINARY_DIR}/plugins)
set(_variants echo nosym badabi failcreate badanswer noinfo badname nonfinite oldtable smoothing
  shorttable)
set(_i 0)
set(_plugin_targets "")
foreach(v IN LISTS _variants)
  set(t swarmloc_estimator_test_${v})
  add_library(${t} MODULE plugins/test_plugins.c)
  target_compile_definitions(${t} PRIVATE VARIANT=${_i} PLUGIN_NAME="test_${v}")
  # The ABI header alone: no swarmloc library is linked.
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/plugins/include)
  # C target: the project's warning set is C++-only, so the C equivalents are spelled here.
  target_compile_options(${t} PRIVATE -std=c99 -Wall -Wextra -Wpedantic
                         $<$<BOOL:${SWARMLOC_WERROR}>:-Werror>)
  set_target_properties(${t} PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${_test_plugin_dir}
                        C_VISIBILITY_PRESET hidden)
  list(APPEND _plugin_targets ${t})
  math(EXPR _i "${_i} + 1")
endforeach()

swarmloc_add_test(test_estimator_loader SOURCES test_loader.cpp test_config.cpp
  LIBS swarmloc_plugin_host ${CMAKE_DL_LIBS})
add_dependencies(test_estimator_loader ${_plugin_targets})
target_compile_definitions(test_estimator_loader PRIVATE
  SWARMLOC_TEST_PLUGIN_DIR="${_test_plugin_dir}")

swarmloc_add_test(test_estimator_json SOURCES test_problem_json.cpp test_calibration_json.cpp
  LIBS swarmloc_plugin_host)
