# `tracker` estimator plugin: libswarmloc_estimator_tracker.so, loaded by name at run time.
# The filter is also a static library so tests can drive it (and its Stats) directly.
add_library(swarmloc_tracker_filter STATIC tracker.cpp)
target_include_directories(swarmloc_tracker_filter PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/core/estimator/include)
target_link_libraries(swarmloc_tracker_filter PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
set_target_properties(swarmloc_tracker_filter PROPERTIES
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
swarmloc_target(swarmloc_tracker_filter)

add_library(swarmloc_estimator_tracker MODULE tracker_plugin.cpp)
target_link_libraries(swarmloc_estimator_tracker PRIVATE swarmloc_tracker_filter)
set_target_properties(swarmloc_estimator_tracker PROPERTIES
  PREFIX "lib"
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${SWARMLOC_PLUGIN_BUILD_DIR})
target_link_options(swarmloc_estimator_tracker PRIVATE -Wl,--no-undefined)
swarmloc_target(swarmloc_estimator_tracker)
install(TARGETS swarmloc_estimator_tracker LIBRARY DESTINATION ${SWARMLOC_PLUGIN_INSTALL_DIR})
