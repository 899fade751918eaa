# swarmloc_core: hardware-free logic. Never includes a Linux or vendor header.
# Each part (geometry, estimator, estimation, sensors, vision, control, runtime, transport,
# sim, ...) is a folder with its own CMakeLists.txt defining swarmloc_<part> and linking it
# into swarmloc_core. Order matters only for parts other parts link to.
add_library(swarmloc_core INTERFACE)
set(_ordered config geometry estimator estimation sensors vision control transport timesync runtime sim)
file(GLOB _all RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS */CMakeLists.txt)
foreach(f IN LISTS _all)
  get_filename_component(d ${f} DIRECTORY)
  if(NOT d IN_LIST _ordered)
    list(APPEND _ordered ${d})
  endif()
endforeach()
foreach(part IN LISTS _ordered)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
