# swarmloc_config: the one YAML reader every config file goes through (unit.yaml, base.yaml,
# scenarios, fault lists): typed getters with ranges, unknown keys refused, and every error
# naming the file, the line and the key path; and the in-place writer of calibrated values
# (yaml_edit.hpp) that keeps a file's comments and key order.
add_library(swarmloc_config src/yaml_reader.cpp src/yaml_edit.cpp)
target_include_directories(swarmloc_config PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swarmloc_config PUBLIC swarmloc_hal yaml-cpp PRIVATE fmt::fmt)
swarmloc_target(swarmloc_config)
target_link_libraries(swarmloc_core INTERFACE swarmloc_config)
