# THREADS: the recovery-listener cases call back into the driver from a second thread.
swarmloc_add_test(test_lidar_lite_v3
  SOURCES test_lidar_lite_v3.cpp test_lidar_over_mcp2221.cpp
  LIBS swarmloc_lidar_lite_v3 swarmloc_lidar_lite_v3_sim swarmloc_hal_mock THREADS)
