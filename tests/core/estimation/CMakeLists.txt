swarmloc_add_test(test_estimation
  SOURCES test_thesis.cpp test_network.cpp test_calibration.cpp
  LIBS swarmloc_estimation)
if(TARGET swarmloc_sensors)
  swarmloc_add_test(test_angular_sigma SOURCES test_angular_sigma.cpp LIBS swarmloc_sensors)
endif()
