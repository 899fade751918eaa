# swarmloc_log: the log sink the unit runtime and the base station write their lines to
# (stderr for the processes, silent or collecting for the simulator and the tests).
add_library(swarmloc_log src/log.cpp)
target_include_directories(swarmloc_log PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swarmloc_log PRIVATE fmt::fmt)
swarmloc_target(swarmloc_log)
target_link_libraries(swarmloc_core INTERFACE swarmloc_log)
