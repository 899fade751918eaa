# swarmloc_record: the base station's log (JSON Lines of the wire codec: what it received and
# sent, and the simulator's ground truth), its reader, and the transport that records it.
add_library(swarmloc_record src/log.cpp src/recording_transport.cpp)
target_include_directories(swarmloc_record PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swarmloc_record
  PUBLIC swarmloc_hal swarmloc_transport swarmloc_geometry nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt)
swarmloc_target(swarmloc_record)
target_link_libraries(swarmloc_core INTERFACE swarmloc_record)
