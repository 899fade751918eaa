# Replays every checked-in fuzz input (fuzz/corpus/<target>/: the seeds and every input a
# fuzzer ever crashed on) through the fuzz targets' own code in the ordinary suite, so the
# regressions run on every build, compiler and sanitizer job, not only under libFuzzer.
# Each fuzz_<t>.cpp is compiled once more with its entry point renamed (one TU per target,
# as each target has its own helpers in an anonymous namespace).
set(_fuzz_targets dxl_packet dxl_bus mcp2221 transport_codec unit_config base_config scenario
    estimate_json calibration_json)
set(_replay_sources "")
foreach(t IN LISTS _fuzz_targets)
  set(_src ${CMAKE_CURRENT_BINARY_DIR}/replay_${t}.cpp)
  file(CONFIGURE OUTPUT ${_src} CONTENT
    "#define LLVMFuzzerTestOneInput swarmloc_fuzz_replay_${t}\n#include \"${PROJECT_SOURCE_DIR}/fuzz/fuzz_${t}.cpp\"\n")
  list(APPEND _replay_sources ${_src})
endforeach()

swarmloc_add_test(test_fuzz_corpus
  SOURCES test_fuzz_corpus.cpp ${_replay_sources}
  LIBS swarmloc_dynamixel swarmloc_hal swarmloc_transport swarmloc_runtime swarmloc_base
       swarmloc_sim swarmloc_plugin_host)
target_include_directories(test_fuzz_corpus PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
target_compile_definitions(test_fuzz_corpus PRIVATE
  SWARMLOC_FUZZ_CORPUS_DIR="${PROJECT_SOURCE_DIR}/fuzz/corpus")
