# Transport security (docs/security.md): the shipped broker config and ACL, started on a
# free loopback port with credentials from scripts/mqtt-credentials, attacked by the cases the
# threat model names. Needs mosquitto, mosquitto_passwd and openssl (scripts/install-deps).
swarmloc_add_test(test_mqtt_security_config
  SOURCES test_credentials.cpp
  LIBS swarmloc_transport swarmloc_runtime swarmloc_base)
if(MOSQUITTO_FOUND)
swarmloc_add_test(test_mqtt_security
  SOURCES test_mqtt_security.cpp secure_broker.cpp
  LIBS swarmloc_transport PkgConfig::MOSQUITTO
  LABELS mqtt THREADS)
# The executables against that broker: base and unit processes (their exit codes, --json, log).
swarmloc_add_test(test_mqtt_security_cli
  SOURCES test_mqtt_security_cli.cpp secure_broker.cpp
  LIBS swarmloc_transport PkgConfig::MOSQUITTO nlohmann_json::nlohmann_json
  LABELS mqtt THREADS)
add_dependencies(test_mqtt_security_cli swarmloc swarmloc_estimator_gaussian)
endif()
