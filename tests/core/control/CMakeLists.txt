swarmloc_add_test(test_control
  SOURCES test_closed_loop.cpp test_servo_controller.cpp
  LIBS swarmloc_control swarmloc_vision)
