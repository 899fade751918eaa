# test_base_config also parses unit.yaml: the transport section must read the same in both.
swarmloc_add_test(test_base SOURCES test_base_station.cpp test_assignment.cpp test_base_config.cpp
  LIBS swarmloc_base swarmloc_runtime)
add_dependencies(test_base swarmloc_estimator_gaussian)
# The loader's test plugins (tests/core/plugin_host): an estimator that answers NaN.
add_dependencies(test_base swarmloc_estimator_test_nonfinite)
target_compile_definitions(test_base PRIVATE
  SWARMLOC_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/core/plugin_host/plugins")
