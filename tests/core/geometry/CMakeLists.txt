swarmloc_add_test(test_geometry SOURCES test_angle.cpp test_gaussian.cpp LIBS swarmloc_geometry)
