# swarmloc_timesync: swarm time. The offset and drift of a unit's clock to the base station's,
# estimated from two-way exchanges over the transport (NTP's four timestamps), the base's
# responder, and the `time: {source: system}` alternative for fleets that discipline their
# realtime clocks (chrony, linuxptp).
add_library(swarmloc_timesync src/clock_sync.cpp src/link_trial.cpp src/swarm_time.cpp src/time_server.cpp)
target_include_directories(swarmloc_timesync PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swarmloc_timesync
  PUBLIC swarmloc_hal swarmloc_config swarmloc_transport PRIVATE fmt::fmt)
swarmloc_target(swarmloc_timesync)
target_link_libraries(swarmloc_core INTERFACE swarmloc_timesync)
