# swarmloc_sensing: sensor models (LiDAR range model and its characterization fit; the
# angular sigma table of §3.4.2.2 reuses InterpolatedTable; a unit's whole characterization
# file). Hardware-free.
#
# The thesis units' characterizations are data, configs/sensors/thesis-S{1,2}.yaml, the one
# source of "Sensor 1" and "Sensor 2": they are read into a generated .cpp here (and the
# build reconfigures when they change), so no run has to find them on disk.
set(_thesis_sensors ${PROJECT_SOURCE_DIR}/configs/sensors)
foreach(_u S1 S2)
  file(READ ${_thesis_sensors}/thesis-${_u}.yaml THESIS_${_u}_YAML)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_thesis_sensors}/thesis-${_u}.yaml)
endforeach()
configure_file(src/thesis_sensors.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/thesis_sensors.cpp @ONLY)

add_library(swarmloc_sensing
  src/angular_sigma.cpp
  src/sensor_characterization.cpp
  src/lidar_characterization.cpp
  src/lidar_model.cpp
  src/measurement_buffer.cpp
  src/model_sections.cpp
  src/plot.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/thesis_sensors.cpp)
target_include_directories(swarmloc_sensing PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(swarmloc_sensing
  PUBLIC swarmloc_hal swarmloc_geometry
  PRIVATE swarmloc_config swarmloc_plot yaml-cpp fmt::fmt)
swarmloc_target(swarmloc_sensing)
target_link_libraries(swarmloc_core INTERFACE swarmloc_sensing)
