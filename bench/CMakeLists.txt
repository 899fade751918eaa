# Google Benchmark binaries (opt-in: -DSWARMLOC_BENCHMARKS=ON, or the `bench` preset).
# Each bench/bench_<name>.cpp listed here becomes one executable bench_<name> in
# ${PROJECT_BINARY_DIR}/bin.
find_package(benchmark REQUIRED)
set(_benches
  bench_detector
  bench_dynamixel
  bench_estimation
  bench_joint
  bench_lidar
  bench_replay
  bench_sequence
  bench_serial_pty
  bench_sim
  bench_smoother
  bench_timesync)
foreach(name IN LISTS _benches)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE benchmark::benchmark swarmloc_core swarmloc_devices
                        swarmloc_dynamixel_sim swarmloc_lidar_lite_v3_sim swarmloc_hal swarmloc_hal_linux
                        swarmloc_hal_mock)
  target_compile_definitions(${name} PRIVATE SWARMLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  swarmloc_target(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endforeach()
