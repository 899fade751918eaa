# One folder per device, each with its driver library and, where it has one, its simulated
# twin as a separate library (swarmloc_<device>_sim). swarmloc_devices: the drivers only.
add_library(swarmloc_devices INTERFACE)
add_subdirectory(dynamixel)
add_subdirectory(lidar_lite_v3)
add_subdirectory(camera)
