swarmloc_add_test(test_plot
  SOURCES test_figure.cpp
  LIBS swarmloc_plot)
