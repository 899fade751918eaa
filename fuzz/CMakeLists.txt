# libFuzzer targets (SWARMLOC_FUZZ=ON, clang; see docs/hardening.md). Each fuzz_<name>.cpp
# is one executable; its seed corpus is corpus/<name>/ and its dictionary, if any,
# dict/<name>.dict. scripts/fuzz builds and runs them all for a bounded time.
add_custom_target(swarmloc_fuzzers)

function(swarmloc_add_fuzzer name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(fuzz_${name} PRIVATE ${F_LIBS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  swarmloc_target(fuzz_${name})
  add_dependencies(swarmloc_fuzzers fuzz_${name})
endfunction()

swarmloc_add_fuzzer(dxl_packet LIBS swarmloc_dynamixel)
swarmloc_add_fuzzer(dxl_bus LIBS swarmloc_dynamixel)
swarmloc_add_fuzzer(mcp2221 LIBS swarmloc_hal)
swarmloc_add_fuzzer(transport_codec LIBS swarmloc_transport)
swarmloc_add_fuzzer(unit_config LIBS swarmloc_runtime)
swarmloc_add_fuzzer(base_config LIBS swarmloc_base)
swarmloc_add_fuzzer(scenario LIBS swarmloc_sim)
swarmloc_add_fuzzer(estimate_json LIBS swarmloc_plugin_host)
swarmloc_add_fuzzer(calibration_json LIBS swarmloc_plugin_host)
