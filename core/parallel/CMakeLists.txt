# swarmloc_parallel: a small fork-join pool for deterministic data-parallel loops (the camera
# twin's rows, the detector's particles).
add_library(swarmloc_parallel src/pool.cpp)
target_include_directories(swarmloc_parallel PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
find_package(Threads REQUIRED)
target_link_libraries(swarmloc_parallel PUBLIC Threads::Threads)
swarmloc_target(swarmloc_parallel)
target_link_libraries(swarmloc_core INTERFACE swarmloc_parallel)
