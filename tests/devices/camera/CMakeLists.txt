file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
swarmloc_add_test(test_camera SOURCES ${_sources} LIBS swarmloc_camera swarmloc_vision swarmloc_hal_mock opencv_imgcodecs)
