# Tests that run the `swarmloc` executable itself (exit codes, --json output, processes).
swarmloc_add_test(test_sim_cli SOURCES test_sim_cli.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_sim_cli swarmloc swarmloc_estimator_gaussian)
# docs/cli.md's JSON conventions on real runs: integers, no float noise, error kinds, provenance.
# `swarmloc replay` and `compare` on the checked-in log (tests/data/swarm-small.log.jsonl).
swarmloc_add_test(test_replay_cli SOURCES test_replay_cli.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_replay_cli swarmloc swarmloc_estimator_gaussian swarmloc_estimator_joint
  swarmloc_estimator_tracker)
swarmloc_add_test(test_json_cli SOURCES test_json_cli.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_json_cli swarmloc swarmloc_estimator_gaussian swarmloc_estimator_joint)
swarmloc_add_test(test_camera_latency_cli SOURCES test_camera_latency_cli.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_camera_latency_cli swarmloc)
# One unit.yaml through calibrate-centre --write, unit, detect, dxl and lidar --config.
swarmloc_add_test(test_unit_config_cli SOURCES test_unit_config_cli.cpp
  LIBS swarmloc_vision opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json)
add_dependencies(test_unit_config_cli swarmloc)
# The conventions every command shares: exit codes, unknown commands, help, progress, streaming.
swarmloc_add_test(test_cli_conventions SOURCES test_cli_conventions.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_cli_conventions swarmloc swarmloc_estimator_gaussian)
if(MOSQUITTO_FOUND)
# The three whole-swarm process tests below run threads (libmosquitto's, in every process) but
# are not THREADS: they count what a fixed stretch of wall-clock time delivers, and at TSan's
# speed the units measure almost nothing in it (docs/hardening.md). Their threads run under
# TSan in test_broker_reach and tests/security; they run under ASan.
# Broker + base + 3 unit processes on loopback, the broker restarted mid-run.
swarmloc_add_test(test_sim_cli_mqtt
  SOURCES test_sim_cli_mqtt.cpp ${PROJECT_SOURCE_DIR}/tests/core/transport/broker.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS integration)
target_include_directories(test_sim_cli_mqtt PRIVATE ${PROJECT_SOURCE_DIR}/tests/core/transport)
add_dependencies(test_sim_cli_mqtt swarmloc swarmloc_estimator_gaussian swarmloc_estimator_joint)
endif()
if(MOSQUITTO_FOUND)
# A `swarmloc unit` process SIGKILLed and restarted mid-run (new epoch, nothing of the
# new run lost); shares the process helpers (process.hpp) with test_sim_cli_mqtt.
swarmloc_add_test(test_faults_mqtt
  SOURCES test_faults_mqtt.cpp ${PROJECT_SOURCE_DIR}/tests/core/transport/broker.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS mqtt)
target_include_directories(test_faults_mqtt PRIVATE ${PROJECT_SOURCE_DIR}/tests/core/transport)
add_dependencies(test_faults_mqtt swarmloc swarmloc_estimator_gaussian)
endif()
if(MOSQUITTO_FOUND)
# Broker + base + 3 unit processes, each in its own time namespace (clocks hours apart), one
# unit rebooted mid-run: swarm time over the real broker.
swarmloc_add_test(test_timens_mqtt
  SOURCES test_timens_mqtt.cpp ${PROJECT_SOURCE_DIR}/tests/core/transport/broker.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS integration)
target_include_directories(test_timens_mqtt PRIVATE ${PROJECT_SOURCE_DIR}/tests/core/transport)
add_dependencies(test_timens_mqtt swarmloc swarmloc_estimator_gaussian)
endif()
if(MOSQUITTO_FOUND)
# A broker that is not there (refused loopback port, a .invalid host name): no broker needed.
swarmloc_add_test(test_broker_reach SOURCES test_broker_reach.cpp LIBS nlohmann_json::nlohmann_json LABELS mqtt THREADS)
add_dependencies(test_broker_reach swarmloc)
endif()
if(MOSQUITTO_FOUND)
# What the apps' BrokerWatch logs about the connection: a session taken over by a client with
# the same id, a broker restart (a private broker, tests/core/transport/broker.hpp).
swarmloc_add_test(test_broker_watch
  SOURCES test_broker_watch.cpp ${PROJECT_SOURCE_DIR}/tests/core/transport/broker.cpp
  LIBS swarmloc_transport swarmloc_runtime CLI11::CLI11 nlohmann_json::nlohmann_json
  LABELS mqtt THREADS)
target_include_directories(test_broker_watch PRIVATE ${PROJECT_SOURCE_DIR}/tests/core/transport
                           ${PROJECT_SOURCE_DIR}/apps)
endif()
# Nonsense input refused with the reason (units, ranges, seeds), calibrate's chi-square test,
# dxl-sim's baud-rate model: the real executable.
swarmloc_add_test(test_inputs_cli SOURCES test_inputs_cli.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_inputs_cli swarmloc)
# `lidar scan` (i2cdetect-style) and `lidar --trace` on the simulated bus.
swarmloc_add_test(test_lidar_scan_cli
  SOURCES test_lidar_scan_cli.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_lidar_scan_cli swarmloc)
if(MOSQUITTO_FOUND)
# `swarmloc unit --check` and bench units against a private broker (and a refused port).
swarmloc_add_test(test_unit_check
  SOURCES test_unit_check.cpp ${PROJECT_SOURCE_DIR}/tests/core/transport/broker.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS mqtt)
target_include_directories(test_unit_check PRIVATE ${PROJECT_SOURCE_DIR}/tests/core/transport)
add_dependencies(test_unit_check swarmloc)
endif()
# The camera tools' `--device sim:` (detect, camera formats).
swarmloc_add_test(test_camera_sim_cli SOURCES test_camera_sim_cli.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_camera_sim_cli swarmloc)
# --view on the real executable: its option errors, and the view end to end, `sim --view`
# loaded by headless Chromium (WARN and nothing checked without it). Not THREADS, though the
# process serves from a thread pool: like the whole-swarm process tests it runs against the
# wall clock; the server's threads run under TSan in test_view_server.
swarmloc_add_test(test_view_cli SOURCES test_view_cli.cpp LIBS nlohmann_json::nlohmann_json
  LABELS integration)
add_dependencies(test_view_cli swarmloc swarmloc_estimator_gaussian swarmloc_estimator_tracker)
