# Catch2 v2 tests, mirroring the source folders. Each test case is its own ctest entry.
find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(swarmloc_catch_main STATIC catch_main.cpp)
target_link_libraries(swarmloc_catch_main PUBLIC Catch2::Catch2)

# swarmloc_add_test(<name> SOURCES a.cpp ... LIBS lib ... [LABELS l ...])
function(swarmloc_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE swarmloc_catch_main ${T_LIBS})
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
  catch_discover_tests(${name} TEST_PREFIX "${name}: "
    PROPERTIES LABELS "${T_LABELS}" TIMEOUT 120
    DISCOVERY_TIMEOUT 30)
endfunction()

# Test folders are one or two levels deep (tests/hal, tests/devices/dynamixel, tests/core/sim);
# a folder with a CMakeLists.txt is a leaf.
file(GLOB _test_lists RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS
  */CMakeLists.txt */*/CMakeLists.txt)
list(SORT _test_lists)
foreach(f IN LISTS _test_lists)
  get_filename_component(dir ${f} DIRECTORY)
  add_subdirectory(${dir})
endforeach()
