swarmloc_add_test(test_transport
  SOURCES test_codec.cpp test_sequence.cpp test_in_process.cpp
  LIBS swarmloc_transport)
if(MOSQUITTO_FOUND)
# Talks to a real Mosquitto broker it starts itself on a free loopback port.
swarmloc_add_test(test_transport_mqtt
  SOURCES test_mqtt.cpp test_mqtt_suback.cpp broker.cpp
  LIBS swarmloc_transport PkgConfig::MOSQUITTO
  LABELS mqtt THREADS)
endif()
