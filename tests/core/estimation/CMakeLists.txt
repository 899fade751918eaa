swarmloc_add_test(test_estimation
  SOURCES test_thesis.cpp test_network.cpp test_calibration.cpp
  LIBS swarmloc_estimation)
