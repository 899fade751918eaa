# test_base_config also parses unit.yaml: the transport section must read the same in both.
swarmloc_add_test(test_base SOURCES test_base_station.cpp test_assignment.cpp test_base_config.cpp
  LIBS swarmloc_base swarmloc_runtime)
add_dependencies(test_base swarmloc_estimator_gaussian)
