swarmloc_add_test(test_sensing
  SOURCES test_angular_sigma.cpp test_lidar_model.cpp test_measurement_buffer.cpp
          test_sensor_characterization.cpp
  LIBS swarmloc_sensing)
