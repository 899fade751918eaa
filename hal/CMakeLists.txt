# The bottom layer, in three libraries by role; none links anything else of swarmloc's.
# Drivers link swarmloc_hal alone, so a driver cannot reach a backend or a mock: the build
# refuses it (Zephyr builds an emulator only when asked).
set(_hal_include
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)

# swarmloc_hal: the interfaces (I2cBus, I2cDevice, ByteStream, GpioLine, VideoSource,
# HidDevice, Clock), Result, and what is written against them only (the MCP2221 protocol
# over a HidDevice). No external dependency beyond the C++ library and threads.
add_library(swarmloc_hal
  src/byte_stream.cpp
  src/clock.cpp
  src/i2c.cpp
  src/i2c_trace.cpp
  src/interpolated_table.cpp
  src/mcp2221_i2c.cpp
  src/result.cpp
  src/usb.cpp
  src/video.cpp)
target_include_directories(swarmloc_hal PUBLIC ${_hal_include})
target_link_libraries(swarmloc_hal PUBLIC Threads::Threads)
swarmloc_target(swarmloc_hal)

# swarmloc_hal_linux: the Linux backends (i2c-dev, termios2 serial, libgpiod, libusb and
# hidapi enumeration, V4L2, the kernel's clocks). The only code that includes Linux or
# vendor headers.
add_library(swarmloc_hal_linux
  linux/device_scan.cpp
  linux/gpio_line.cpp
  linux/i2c_dev.cpp
  linux/kernel_clock.cpp
  linux/serial_port.cpp
  linux/termios2.cpp
  linux/usb_enum.cpp
  linux/v4l2_video.cpp)
target_link_libraries(swarmloc_hal_linux
  PUBLIC swarmloc_hal
  PRIVATE PkgConfig::GPIOD PkgConfig::LIBUSB PkgConfig::HIDAPI)
swarmloc_target(swarmloc_hal_linux)

# swarmloc_hal_mock: the mock backends simulators attach to (I2C bus and register-file
# target, GPIO line, HID device, MCP2221 emulator, video source), for tests, the world
# simulator and `sim:` endpoints.
add_library(swarmloc_hal_mock
  mock/mock_gpio.cpp
  mock/mock_hid.cpp
  mock/mock_i2c.cpp
  mock/mock_mcp2221.cpp
  mock/mock_video.cpp)
target_link_libraries(swarmloc_hal_mock PUBLIC swarmloc_hal)
swarmloc_target(swarmloc_hal_mock)
