# swarmloc_vision: landmark detection (thesis §3.3.2) and the synthetic-frame renderer.
add_library(swarmloc_vision
  src/image.cpp src/paint.cpp src/particle_detector.cpp src/opencv_baseline.cpp src/render.cpp)
target_include_directories(swarmloc_vision PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(swarmloc_vision
  PUBLIC swarmloc_hal swarmloc_geometry swarmloc_parallel opencv_core yaml-cpp
  PRIVATE opencv_imgproc)
target_include_directories(swarmloc_vision SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
swarmloc_target(swarmloc_vision)
target_link_libraries(swarmloc_core INTERFACE swarmloc_vision)
