swarmloc_add_test(test_log SOURCES test_log.cpp LIBS swarmloc_log)
