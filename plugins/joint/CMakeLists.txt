# `joint` estimator plugin: libswarmloc_estimator_joint.so, loaded by name at run time.
# The solver is also a static library so tests can drive it (and its Report) directly.
add_library(swarmloc_joint_solver STATIC joint_solver.cpp)
target_include_directories(swarmloc_joint_solver PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/plugins/include
  ${PROJECT_SOURCE_DIR}/plugins/common)
target_link_libraries(swarmloc_joint_solver PUBLIC Eigen3::Eigen PRIVATE swarmloc_geometry nlohmann_json::nlohmann_json)
set_target_properties(swarmloc_joint_solver PROPERTIES
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
swarmloc_target(swarmloc_joint_solver)

swarmloc_add_plugin(joint SOURCES joint_plugin.cpp LIBS swarmloc_joint_solver)
