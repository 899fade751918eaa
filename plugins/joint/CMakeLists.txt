# `joint` estimator plugin: libswarmloc_estimator_joint.so, loaded by name at run time.
# The solver is also a static library so tests can drive it (and its Report) directly.
add_library(swarmloc_joint_solver STATIC joint_solver.cpp)
target_include_directories(swarmloc_joint_solver PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/core/estimator/include)
target_link_libraries(swarmloc_joint_solver PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
set_target_properties(swarmloc_joint_solver PROPERTIES
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
swarmloc_target(swarmloc_joint_solver)

add_library(swarmloc_estimator_joint MODULE joint_plugin.cpp)
target_link_libraries(swarmloc_estimator_joint PRIVATE swarmloc_joint_solver)
set_target_properties(swarmloc_estimator_joint PROPERTIES
  PREFIX "lib"
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${SWARMLOC_PLUGIN_BUILD_DIR})
target_link_options(swarmloc_estimator_joint PRIVATE -Wl,--no-undefined)
swarmloc_target(swarmloc_estimator_joint)
install(TARGETS swarmloc_estimator_joint LIBRARY DESTINATION ${SWARMLOC_PLUGIN_INSTALL_DIR})
