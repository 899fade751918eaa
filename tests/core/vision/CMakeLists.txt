swarmloc_add_test(test_vision
  SOURCES test_colour.cpp test_detector.cpp test_no_alloc.cpp test_render.cpp
  LIBS swarmloc_vision opencv_imgproc)
