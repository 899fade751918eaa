swarmloc_add_test(test_runtime
  SOURCES test_unit_config.cpp test_unit_runtime.cpp test_hardware.cpp test_target_selection.cpp
          test_target_cycle.cpp test_periodic_task.cpp test_recovery.cpp test_epoch.cpp
          test_controller_xl430.cpp
  LIBS swarmloc_runtime swarmloc_harness swarmloc_hal_linux swarmloc_hal_mock swarmloc_dynamixel_sim
       swarmloc_lidar_lite_v3_sim)
add_dependencies(test_runtime swarmloc_estimator_gaussian)
