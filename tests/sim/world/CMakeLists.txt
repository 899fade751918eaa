swarmloc_add_test(test_sim
  SOURCES test_world.cpp test_render.cpp test_scenario.cpp test_report.cpp test_thesis_accuracy.cpp
  LIBS swarmloc_sim opencv_core opencv_imgproc fmt::fmt)
