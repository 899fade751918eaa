# swarmloc_transport: measurement / pose / schedule messages, their versioned JSON codec,
# receiver-side sequence accounting, an in-process bus and an MQTT backend (libmosquitto).
add_library(swarmloc_transport
  src/messages.cpp
  src/codec.cpp
  src/sequence.cpp
  src/in_process.cpp
  src/mqtt_credentials.cpp
  src/config.cpp)
target_include_directories(swarmloc_transport PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swarmloc_transport
  PUBLIC swarmloc_hal swarmloc_config
  PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
# The MQTT backend is the only file that includes a vendor header (mosquitto.h).
if(MOSQUITTO_FOUND)
  target_sources(swarmloc_transport PRIVATE src/mqtt.cpp)
  target_link_libraries(swarmloc_transport PRIVATE PkgConfig::MOSQUITTO)
  target_compile_definitions(swarmloc_transport PUBLIC SWARMLOC_HAVE_MQTT=1)
else()
  target_sources(swarmloc_transport PRIVATE src/mqtt_unavailable.cpp)
  target_compile_definitions(swarmloc_transport PUBLIC SWARMLOC_HAVE_MQTT=0)
endif()
swarmloc_target(swarmloc_transport)
target_link_libraries(swarmloc_core INTERFACE swarmloc_transport)
