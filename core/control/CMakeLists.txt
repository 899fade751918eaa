# swarmloc_control: the servo controller (it reads the head through core/sensing's time-stamped
# measurement buffer, thesis §3.3.1) with search, tracking, latency/velocity prediction and slew gating (§3.3.3, §6.3).
add_library(swarmloc_control src/servo_controller.cpp)
target_include_directories(swarmloc_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The head turns in the XL430's encoder steps (dynamixel/angle.hpp, header-only constants).
target_link_libraries(swarmloc_control PUBLIC swarmloc_hal swarmloc_sensing swarmloc_vision swarmloc_dynamixel)
swarmloc_target(swarmloc_control)
target_link_libraries(swarmloc_core INTERFACE swarmloc_control)
