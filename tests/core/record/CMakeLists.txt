swarmloc_add_test(test_record SOURCES test_log.cpp LIBS swarmloc_record)
