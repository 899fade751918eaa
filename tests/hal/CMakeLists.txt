swarmloc_add_test(test_hal SOURCES
  test_result.cpp
  test_clock.cpp
  LIBS swarmloc_hal)
