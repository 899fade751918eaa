file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
list(FILTER _sources EXCLUDE REGEX "test_uvc_camera_sim\\.cpp$")
swarmloc_add_test(test_camera SOURCES ${_sources} LIBS swarmloc_camera swarmloc_vision opencv_imgcodecs)
# The camera twin on its own: it needs the HAL mocks only.
swarmloc_add_test(test_camera_sim SOURCES test_uvc_camera_sim.cpp LIBS swarmloc_camera_sim)
