# Transport security (issue 9, docs/security.md): the shipped broker config and ACL, started on a
# free loopback port with credentials from scripts/mqtt-credentials, attacked by the cases the
# threat model names. Needs mosquitto, mosquitto_passwd and openssl (scripts/install-deps).
if(MOSQUITTO_FOUND)
swarmloc_add_test(test_mqtt_security
  SOURCES test_mqtt_security.cpp secure_broker.cpp
  LIBS swarmloc_transport PkgConfig::MOSQUITTO
  LABELS mqtt)
endif()
