# swarmloc_core: hardware-free logic. Never includes a Linux or vendor header.
add_library(swarmloc_core INTERFACE)
foreach(part geometry estimator estimation vision control runtime transport sim)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
