# swarmloc_accuracy: Cramér–Rao bound, fresh-noise Monte-Carlo, RMSE/√CRLB and NEES.
add_library(swarmloc_accuracy STATIC src/accuracy.cpp src/networks.cpp)
target_include_directories(swarmloc_accuracy PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swarmloc_accuracy
  PUBLIC swarmloc_estimation swarmloc_geometry swarmloc_hal nlohmann_json::nlohmann_json Eigen3::Eigen)
swarmloc_target(swarmloc_accuracy)
target_link_libraries(swarmloc_core INTERFACE swarmloc_accuracy)
