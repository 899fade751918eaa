swarmloc_add_test(test_timesync
  SOURCES test_clock_sync.cpp test_swarm_time.cpp
  LIBS swarmloc_timesync)
