swarmloc_add_test(test_parallel SOURCES test_pool.cpp LIBS swarmloc_parallel THREADS)
