swarmloc_add_test(test_runtime
  SOURCES test_unit_config.cpp test_unit_runtime.cpp test_hardware.cpp
  LIBS swarmloc_runtime swarmloc_harness)
add_dependencies(test_runtime swarmloc_estimator_gaussian)
