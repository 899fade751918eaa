# swarmloc_geometry: poses, Gaussians and angles on the circle, the thesis's physical
# constants. Header-light (Eigen, and the HAL's header-only units.hpp for π and the angle wrap,
# not the HAL library), and position independent so that estimator plugins can link it
# statically.
add_library(swarmloc_geometry STATIC src/angle.cpp src/gaussian.cpp)
target_include_directories(swarmloc_geometry PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/hal/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swarmloc_geometry PUBLIC Eigen3::Eigen)
set_target_properties(swarmloc_geometry PROPERTIES POSITION_INDEPENDENT_CODE ON)
swarmloc_target(swarmloc_geometry)
target_link_libraries(swarmloc_core INTERFACE swarmloc_geometry)
