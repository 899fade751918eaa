# swarmloc_devices: one folder per device, each with its driver and its simulated twin.
add_library(swarmloc_devices INTERFACE)
foreach(dev dynamixel lidar_lite_v3 camera)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dev}/CMakeLists.txt)
    add_subdirectory(${dev})
  endif()
endforeach()
