# swarmloc_view: the browser view of a base station (docs/view.md): the snapshot of what the
# base knows (snapshot.hpp) and the read-only HTTP server that hands it out as Server-Sent
# Events (server.hpp), on Debian's header-only cpp-httplib.
#
# The page (page/view.html, HTML with its script and style inline) is compiled into the library
# as a raw string: the binary serves every byte of it, nothing is fetched from elsewhere.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/page/view.html SWARMLOC_VIEW_PAGE)
configure_file(src/page.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/page.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/page/view.html)
add_library(swarmloc_view src/snapshot.cpp src/server.cpp ${CMAKE_CURRENT_BINARY_DIR}/page.cpp)
target_include_directories(swarmloc_view
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swarmloc_view
  PUBLIC swarmloc_base swarmloc_hal nlohmann_json::nlohmann_json
  PRIVATE swarmloc_jsonfmt httplib::httplib fmt::fmt Threads::Threads)
swarmloc_target(swarmloc_view)
target_link_libraries(swarmloc_core INTERFACE swarmloc_view)
