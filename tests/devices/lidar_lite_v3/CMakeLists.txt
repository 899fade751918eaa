file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
swarmloc_add_test(test_lidar_lite_v3 SOURCES ${_sources} LIBS swarmloc_lidar_lite_v3 swarmloc_hal)
