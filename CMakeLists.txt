cmake_minimum_required(VERSION 3.25)
project(swarmloc VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Collaborative localization stack for swarm sensor units")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(SWARMLOC_WERROR "Treat warnings as errors (CI turns this on)" OFF)
set(SWARMLOC_SANITIZE "" CACHE STRING "Sanitizers: '', 'address;undefined' or 'thread'")
option(SWARMLOC_BENCHMARKS "Build the Google Benchmark binaries" OFF)
option(SWARMLOC_TESTS "Build the Catch2 test suite" ON)
option(SWARMLOC_FUZZ "Build the libFuzzer targets in fuzz/ (clang; scripts/fuzz runs them)" OFF)

include(GNUInstallDirs)
include(cmake/SwarmlocWarnings.cmake)

# Every dependency is a Debian 12 package (scripts/install-deps installs them).
find_package(PkgConfig REQUIRED)
pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET libgpiod>=1.6)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
pkg_check_modules(HIDAPI REQUIRED IMPORTED_TARGET hidapi-hidraw)
pkg_check_modules(MOSQUITTO IMPORTED_TARGET libmosquitto)
# Figures (core/plot): the PNG surface and the text metrics.
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo>=1.16 cairo-png)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Threads REQUIRED)
# core/view: the browser view's HTTP server, Debian's libcpp-httplib-dev (cmake/FindHttplib.cmake
# says why this one and how it is found): the target httplib::httplib.
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
find_package(Httplib 0.11 REQUIRED)

# Plugins are found at run time in the build tree first.
set(SWARMLOC_PLUGIN_BUILD_DIR "${PROJECT_BINARY_DIR}/plugins")
set(SWARMLOC_PLUGIN_INSTALL_DIR "${CMAKE_INSTALL_FULL_LIBDIR}/swarmloc/plugins")

add_subdirectory(hal)
add_subdirectory(devices)
add_subdirectory(core)
add_subdirectory(plugins)
add_subdirectory(sim)
add_subdirectory(apps)
add_subdirectory(udev)

if(SWARMLOC_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SWARMLOC_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(SWARMLOC_FUZZ)
  add_subdirectory(fuzz)
endif()
