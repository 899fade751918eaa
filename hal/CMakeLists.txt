# swarmloc_hal: interfaces, mock backends and Linux backends. The bottom layer: it links
# nothing of swarmloc's. Only hal/linux/ includes Linux or vendor headers.
add_library(swarmloc_hal
  src/result.cpp
  src/clock.cpp
  src/i2c.cpp
  src/byte_stream.cpp
  src/usb.cpp
  src/video.cpp
)
target_include_directories(swarmloc_hal PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swarmloc_hal PUBLIC Threads::Threads)
swarmloc_target(swarmloc_hal)

# Mock backends (mock/) and Linux backends (linux/) add their sources here.
include(mock/sources.cmake OPTIONAL)
include(linux/sources.cmake OPTIONAL)
