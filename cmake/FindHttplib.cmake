# FindHttplib: cpp-httplib, the HTTP server of the live view (core/view, docs/view.md).
#
# Why this one: small (one header to read), packaged by Debian (libcpp-httplib-dev, 0.11 in
# Debian 12), with a thread pool of its own, so no client's I/O ever runs on the base station's
# loop, per-connection read and write timeouts, and chunked responses for Server-Sent Events.
#
# Debian builds it as a shared library as well (libcpp-httplib0.11, its pkg-config file
# cpp-httplib.pc): the header then only declares what the library defines. The pkg-config file
# is used where it exists; otherwise a bare httplib.h is used header-only.
#
# Defines the target httplib::httplib and Httplib_VERSION.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(PC_HTTPLIB QUIET IMPORTED_TARGET cpp-httplib)
endif()
find_path(HTTPLIB_INCLUDE_DIR httplib.h HINTS ${PC_HTTPLIB_INCLUDE_DIRS})
if(HTTPLIB_INCLUDE_DIR AND EXISTS ${HTTPLIB_INCLUDE_DIR}/httplib.h)
  file(STRINGS ${HTTPLIB_INCLUDE_DIR}/httplib.h _httplib_version_line
       REGEX "#define CPPHTTPLIB_VERSION")
  string(REGEX MATCH "[0-9]+\\.[0-9]+\\.[0-9]+" Httplib_VERSION "${_httplib_version_line}")
endif()
if(NOT Httplib_VERSION AND PC_HTTPLIB_VERSION)
  set(Httplib_VERSION ${PC_HTTPLIB_VERSION})
endif()

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(Httplib
  REQUIRED_VARS HTTPLIB_INCLUDE_DIR
  VERSION_VAR Httplib_VERSION
  REASON_FAILURE_MESSAGE "install libcpp-httplib-dev (scripts/install-deps)")

if(Httplib_FOUND AND NOT TARGET httplib::httplib)
  add_library(httplib::httplib INTERFACE IMPORTED)
  if(TARGET PkgConfig::PC_HTTPLIB)
    target_link_libraries(httplib::httplib INTERFACE PkgConfig::PC_HTTPLIB Threads::Threads)
  else()
    target_include_directories(httplib::httplib INTERFACE ${HTTPLIB_INCLUDE_DIR})
    target_link_libraries(httplib::httplib INTERFACE Threads::Threads)
  endif()
endif()
mark_as_advanced(HTTPLIB_INCLUDE_DIR)
