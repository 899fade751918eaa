# swarmloc_sensors: sensor models (LiDAR range model and its characterization fit; the
# angular sigma table of §3.4.2.2 reuses InterpolatedTable). Hardware-free.
add_library(swarmloc_sensors
  src/angular_sigma.cpp
  src/interpolated_table.cpp
  src/lidar_characterization.cpp
  src/lidar_model.cpp
  src/plot.cpp)
target_include_directories(swarmloc_sensors PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swarmloc_sensors
  PUBLIC swarmloc_hal
  PRIVATE yaml-cpp opencv_core opencv_imgproc opencv_imgcodecs)
swarmloc_target(swarmloc_sensors)
target_link_libraries(swarmloc_core INTERFACE swarmloc_sensors)
