# `tracker` estimator plugin: libswarmloc_estimator_tracker.so, loaded by name at run time.
# The filter is also a static library so tests can drive it (and its Stats) directly.
add_library(swarmloc_tracker_filter STATIC tracker.cpp)
target_include_directories(swarmloc_tracker_filter PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/plugins/include
  ${PROJECT_SOURCE_DIR}/plugins/common)
target_link_libraries(swarmloc_tracker_filter PUBLIC Eigen3::Eigen PRIVATE swarmloc_geometry nlohmann_json::nlohmann_json)
set_target_properties(swarmloc_tracker_filter PROPERTIES
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
swarmloc_target(swarmloc_tracker_filter)

swarmloc_add_plugin(tracker SOURCES tracker_plugin.cpp LIBS swarmloc_tracker_filter)
