swarmloc_add_test(test_joint SOURCES test_joint.cpp LIBS swarmloc_joint_solver ${CMAKE_DL_LIBS})
target_include_directories(test_joint PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(test_joint swarmloc_estimator_joint)
