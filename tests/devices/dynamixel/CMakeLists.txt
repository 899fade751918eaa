# Dynamixel protocol, bus master, XL430 driver and simulator. test_dxl runs on the in-memory
# simulated stream with a ManualClock (deterministic); test_dxl_pty runs the same driver
# through the real termios backend against the simulator on a pseudo-terminal.
swarmloc_add_test(test_dxl
  SOURCES test_protocol.cpp test_bus.cpp test_xl430.cpp test_angle.cpp
  LIBS swarmloc_dynamixel)
swarmloc_add_test(test_dxl_pty
  SOURCES test_pty.cpp
  LIBS swarmloc_dynamixel
  LABELS unit pty)
