# swarmloc_core: hardware-free logic. Never includes a Linux or vendor header (the unit
# runtime reaches the hardware through swarmloc_hal_linux, the harness through the mocks and
# the device simulators). Each part is a folder with its own CMakeLists.txt defining
# swarmloc_<part> and linking it into swarmloc_core; a new part adds its folder here.
# target_link_libraries resolves target names at generate time, so the order is free.
add_library(swarmloc_core INTERFACE)
add_subdirectory(accuracy)
add_subdirectory(base)
add_subdirectory(config)
add_subdirectory(control)
add_subdirectory(estimation)
add_subdirectory(geometry)
add_subdirectory(jsonfmt)
add_subdirectory(log)
add_subdirectory(parallel)
add_subdirectory(plot)
add_subdirectory(plugin_host)
add_subdirectory(record)
add_subdirectory(runtime)
add_subdirectory(sensing)
add_subdirectory(timesync)
add_subdirectory(transport)
add_subdirectory(view)
add_subdirectory(vision)
