# The view's snapshot against a base station on the in-process bus (the gaussian plugin).
swarmloc_add_test(test_view_snapshot SOURCES test_snapshot.cpp
  LIBS swarmloc_view swarmloc_transport)
add_dependencies(test_view_snapshot swarmloc_estimator_gaussian)
# The view's HTTP server on 127.0.0.1: its thread pool and the tests' own client threads.
swarmloc_add_test(test_view_server SOURCES test_server.cpp LIBS swarmloc_view THREADS)
