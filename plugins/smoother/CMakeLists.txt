# `smoother` estimator plugin: libswarmloc_estimator_smoother.so, loaded by name at run time.
# The smoother is also a static library so tests can drive it (and its Stats) directly.
add_library(swarmloc_smoother STATIC smoother.cpp)
target_include_directories(swarmloc_smoother PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/plugins/include
  ${PROJECT_SOURCE_DIR}/plugins/common)
target_link_libraries(swarmloc_smoother PUBLIC Eigen3::Eigen PRIVATE swarmloc_geometry nlohmann_json::nlohmann_json)
set_target_properties(swarmloc_smoother PROPERTIES
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
swarmloc_target(swarmloc_smoother)

swarmloc_add_plugin(smoother SOURCES smoother_plugin.cpp LIBS swarmloc_smoother)
