# Dynamixel protocol, bus master, XL430 driver and simulator. test_dxl runs on the in-memory
# simulated stream with a ManualClock (deterministic); test_dxl_pty runs the same driver
# through the real termios backend against the simulator on a pseudo-terminal.
swarmloc_add_test(test_dxl
  SOURCES test_protocol.cpp test_bus.cpp test_xl430.cpp test_angle.cpp test_trace.cpp
  LIBS swarmloc_dynamixel swarmloc_dynamixel_sim)
swarmloc_add_test(test_dxl_pty
  SOURCES test_pty.cpp
  LIBS swarmloc_dynamixel swarmloc_dynamixel_sim swarmloc_hal_linux
  THREADS)
# `swarmloc dxl` end to end, against the in-process simulator and the pty simulator. Builds
# the subcommand's own sources (and the --config helper, apps/unit_devices) so it does not
# depend on every other subcommand.
swarmloc_add_test(test_dxl_cli
  SOURCES test_cli.cpp test_cli_bringup.cpp dxl_cli_run.cpp
    ${PROJECT_SOURCE_DIR}/apps/cmd_dxl.cpp ${PROJECT_SOURCE_DIR}/apps/cli.cpp
    ${PROJECT_SOURCE_DIR}/apps/unit_devices.cpp
  LIBS swarmloc_dynamixel swarmloc_dynamixel_sim swarmloc_hal swarmloc_hal_linux swarmloc_runtime
       swarmloc_jsonfmt CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt
  THREADS)
target_include_directories(test_dxl_cli PRIVATE ${PROJECT_SOURCE_DIR}/apps)
