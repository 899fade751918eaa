# swarmloc_estimation: the estimation scheme of thesis Chapter 4 (individual and collaborative
# landmark position, inter-calibration, collaborative pose, the network solve of Fig. 3.1),
# repeated-measurement merging (eq. 3.5/3.6), sensor pose calibration (eq. 3.7-3.11) and the
# angular σ(d) table of §3.4.2.2. Eigen only; position independent so plugins can link it.
add_library(swarmloc_estimation STATIC
  src/calibration.cpp
  src/chi2.cpp
  src/network.cpp
  src/thesis.cpp
  src/validate.cpp)
target_include_directories(swarmloc_estimation PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swarmloc_estimation PUBLIC swarmloc_geometry swarmloc_hal PRIVATE fmt::fmt)
set_target_properties(swarmloc_estimation PROPERTIES POSITION_INDEPENDENT_CODE ON)
swarmloc_target(swarmloc_estimation)
target_link_libraries(swarmloc_core INTERFACE swarmloc_estimation)
