# `gaussian` estimator plugin: the thesis Chapter 4 scheme (core/estimation's network solve)
# behind the C ABI, as libswarmloc_estimator_gaussian.so.
swarmloc_add_plugin(gaussian SOURCES gaussian_plugin.cpp LIBS swarmloc_estimator_abi swarmloc_estimation nlohmann_json::nlohmann_json fmt::fmt)
