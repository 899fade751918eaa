# Estimator plugins: each folder builds one shared library
# libswarmloc_estimator_<name>.so into ${SWARMLOC_PLUGIN_BUILD_DIR}.
file(GLOB _plugin_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} *)
foreach(p IN LISTS _plugin_dirs)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${p} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${p}/CMakeLists.txt)
    add_subdirectory(${p})
  endif()
endforeach()
