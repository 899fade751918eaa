file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
swarmloc_add_test(test_control SOURCES ${_sources} LIBS swarmloc_control swarmloc_vision)
