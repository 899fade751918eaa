# swarmloc_jsonfmt: how every JSON document swarmloc writes spells its numbers (the CLI's
# --json output, report.json): integers as integers, other numbers without float noise.
add_library(swarmloc_jsonfmt src/jsonfmt.cpp)
target_include_directories(swarmloc_jsonfmt PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swarmloc_jsonfmt PUBLIC nlohmann_json::nlohmann_json)
swarmloc_target(swarmloc_jsonfmt)
# Not in swarmloc_core's interface: only the writers of JSON documents (apps/, sim/world's
# report) link it.
