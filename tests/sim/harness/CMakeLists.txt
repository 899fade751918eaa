swarmloc_add_test(test_harness SOURCES test_scenarios.cpp test_harness_clock.cpp test_sim_camera.cpp test_bench.cpp test_replay.cpp LIBS swarmloc_harness nlohmann_json::nlohmann_json)
add_dependencies(test_harness swarmloc_estimator_gaussian swarmloc_estimator_tracker)
# Faults injected end to end, and their scenario / --faults syntax.
swarmloc_add_test(test_faults SOURCES test_faults.cpp test_faults_spec.cpp LIBS swarmloc_harness)
add_dependencies(test_faults swarmloc_estimator_gaussian)
# The scenario runner's worker pool (threads > 1), on its own for the TSan job.
swarmloc_add_test(test_harness_threads SOURCES test_threads.cpp LIBS swarmloc_harness nlohmann_json::nlohmann_json THREADS)
add_dependencies(test_harness_threads swarmloc_estimator_gaussian swarmloc_estimator_tracker)
