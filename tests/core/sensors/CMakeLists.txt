swarmloc_add_test(test_sensors
  SOURCES test_lidar_model.cpp test_sensor_characterization.cpp
  LIBS swarmloc_sensors)
