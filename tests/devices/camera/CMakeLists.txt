swarmloc_add_test(test_camera SOURCES test_camera.cpp test_camera_session.cpp
  LIBS swarmloc_camera swarmloc_vision swarmloc_hal_mock opencv_imgcodecs)
# The camera twin on its own: it needs the HAL mocks only.
swarmloc_add_test(test_camera_sim SOURCES test_uvc_camera_sim.cpp LIBS swarmloc_camera_sim)
