# swarmloc_plot: figures drawn once, written as SVG (our writer: text stays searchable) and
# PNG (cairo's image surface), with 1-2-5 ticks and legends. Used by the simulator's report
# and the LiDAR characterization figure.
add_library(swarmloc_plot src/figure.cpp)
target_include_directories(swarmloc_plot PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(swarmloc_plot PUBLIC swarmloc_hal PRIVATE PkgConfig::CAIRO fmt::fmt)
swarmloc_target(swarmloc_plot)
target_link_libraries(swarmloc_core INTERFACE swarmloc_plot)
