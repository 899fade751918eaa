# swarmloc_hal: interfaces, mock backends and Linux backends. The bottom layer: it links
# nothing of swarmloc's. Only hal/linux/ includes Linux or vendor headers.
file(GLOB _hal_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/mock/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/linux/*.cpp)
add_library(swarmloc_hal ${_hal_sources})
target_include_directories(swarmloc_hal PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swarmloc_hal
  PUBLIC Threads::Threads
  PRIVATE PkgConfig::GPIOD PkgConfig::LIBUSB PkgConfig::HIDAPI)
swarmloc_target(swarmloc_hal)
