# swarmloc_dynamixel: Protocol 2.0 codec and bus master and the XL430-W250-T driver, on the
# HAL interfaces only. swarmloc_dynamixel_sim: the packet-level simulator (sim/), which tests
# and the world simulator attach to a ByteStream; the driver never links it.
add_library(swarmloc_dynamixel
  src/protocol.cpp
  src/bus.cpp
  src/control_table.cpp
  src/angle.cpp
  src/xl430.cpp
  src/trace.cpp)
target_include_directories(swarmloc_dynamixel PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swarmloc_dynamixel PUBLIC swarmloc_hal)
swarmloc_target(swarmloc_dynamixel)
target_link_libraries(swarmloc_devices INTERFACE swarmloc_dynamixel)

# The simulated servos speak the protocol through the same codec and control table.
add_library(swarmloc_dynamixel_sim
  sim/sim_xl430.cpp
  sim/sim_bus.cpp
  sim/sim_stream.cpp
  sim/sim_server.cpp)
target_link_libraries(swarmloc_dynamixel_sim PUBLIC swarmloc_dynamixel)
swarmloc_target(swarmloc_dynamixel_sim)
