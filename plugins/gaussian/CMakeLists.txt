# `gaussian` estimator plugin: the thesis Chapter 4 scheme (core/estimation's network solve)
# behind the C ABI, as libswarmloc_estimator_gaussian.so.
add_library(swarmloc_estimator_gaussian MODULE gaussian_plugin.cpp)
target_link_libraries(swarmloc_estimator_gaussian PRIVATE
  swarmloc_estimator_abi swarmloc_estimation nlohmann_json::nlohmann_json fmt::fmt)
set_target_properties(swarmloc_estimator_gaussian PROPERTIES
  PREFIX "lib"
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${SWARMLOC_PLUGIN_BUILD_DIR})
target_link_options(swarmloc_estimator_gaussian PRIVATE -Wl,--no-undefined)
swarmloc_target(swarmloc_estimator_gaussian)
install(TARGETS swarmloc_estimator_gaussian LIBRARY DESTINATION ${SWARMLOC_PLUGIN_INSTALL_DIR})
