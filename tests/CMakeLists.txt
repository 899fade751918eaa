# Catch2 v2 tests, mirroring the source folders. Each test case is its own ctest entry.
find_package(Catch2 2 REQUIRED)
include(Catch)

# The optimization level of the test code itself (the test sources, Catch's main and what a
# test compiles in), after the build type's: e.g. -O0 in the sanitizer builds and -O1 in
# scripts/test. The libraries and executables under test keep the build type's level; the
# tests' own code is glue around them, and at -O2 half the build's compile time went to it
# (Catch's assertion macros expand to a lot for the optimizer). Empty: the build type's level.
set(SWARMLOC_TEST_OPTIMIZE "" CACHE STRING "Optimization flag for the test sources only (e.g. -O0, -O1); empty = the build type's")

add_library(swarmloc_catch_main STATIC catch_main.cpp)
target_link_libraries(swarmloc_catch_main PUBLIC Catch2::Catch2)
target_compile_options(swarmloc_catch_main PRIVATE ${SWARMLOC_TEST_OPTIMIZE})

# swarmloc_add_test(<name> SOURCES a.cpp ... LIBS lib ... [LABELS l] [THREADS])
# THREADS: the executable (or a process it starts) runs more than one thread: a worker pool,
# libmosquitto's network thread, a pty simulator's thread, a test's own threads. Only those
# can have a data race, so only those are built and run by the TSan job
# (scripts/test-sanitizers tsan; target swarmloc_threaded_tests, list in
# <build>/threaded-tests.txt).
function(swarmloc_add_test name)
  cmake_parse_arguments(T "THREADS" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE swarmloc_catch_main ${T_LIBS})
  target_compile_options(${name} PRIVATE ${SWARMLOC_TEST_OPTIMIZE})
  # Shared test helpers: #include "support/loopback.hpp", "apps/process.hpp".
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    SWARMLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SWARMLOC_BINARY_DIR="${PROJECT_BINARY_DIR}")
  swarmloc_target(${name})
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  # Catch.cmake (CMake 3.25) flattens a list inside PROPERTIES, so each extra label would
  # become a property name of its own: one label per test executable.
  list(LENGTH T_LABELS _n)
  if(_n GREATER 1)
    message(FATAL_ERROR "swarmloc_add_test(${name}): one label only, got '${T_LABELS}'")
  endif()
  # --warn NoTests: a test whose name does not reach Catch intact (a ';' splits it into two
  # CMake list items) matches no test case and FAILS instead of passing with nothing run.
  catch_discover_tests(${name} TEST_PREFIX "${name}: "
    EXTRA_ARGS --warn NoTests
    PROPERTIES LABELS "${T_LABELS}" TIMEOUT 120
    DISCOVERY_TIMEOUT 30)
  if(T_THREADS)
    set_property(GLOBAL APPEND PROPERTY SWARMLOC_THREADED_TESTS ${name})
  endif()
endfunction()

# One folder per tested library (tests/hal, tests/devices/dynamixel, tests/sim/world); a new
# test folder is added here.
add_subdirectory(apps)
add_subdirectory(core/accuracy)
add_subdirectory(core/base)
add_subdirectory(core/config)
add_subdirectory(core/control)
add_subdirectory(core/estimation)
add_subdirectory(core/geometry)
add_subdirectory(core/jsonfmt)
add_subdirectory(core/log)
add_subdirectory(core/parallel)
add_subdirectory(core/plot)
add_subdirectory(core/plugin_host)
add_subdirectory(core/record)
add_subdirectory(core/runtime)
add_subdirectory(core/sensing)
add_subdirectory(core/timesync)
add_subdirectory(core/transport)
add_subdirectory(core/view)
add_subdirectory(core/vision)
add_subdirectory(devices/camera)
add_subdirectory(docs)
add_subdirectory(devices/dynamixel)
add_subdirectory(devices/lidar_lite_v3)
add_subdirectory(fuzz)
add_subdirectory(hal)
add_subdirectory(plugins/gaussian)
add_subdirectory(plugins/joint)
add_subdirectory(plugins/smoother)
add_subdirectory(plugins/tracker)
add_subdirectory(security)
add_subdirectory(sim/harness)
add_subdirectory(sim/world)

get_property(_threaded GLOBAL PROPERTY SWARMLOC_THREADED_TESTS)
add_custom_target(swarmloc_threaded_tests)
add_dependencies(swarmloc_threaded_tests ${_threaded})
list(JOIN _threaded "\n" _threaded_lines)
file(WRITE ${PROJECT_BINARY_DIR}/threaded-tests.txt "${_threaded_lines}\n")
