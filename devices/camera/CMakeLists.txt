# swarmloc_camera: camera mode selection, colour-control locking, frame decoding and the
# See3CAM HID extension controls, on top of hal::VideoSource / hal::HidDevice.
add_library(swarmloc_camera src/camera.cpp src/camera_session.cpp src/see3cam.cpp)
target_include_directories(swarmloc_camera PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(swarmloc_camera SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(swarmloc_camera PUBLIC swarmloc_hal opencv_core PRIVATE opencv_imgproc opencv_imgcodecs)
swarmloc_target(swarmloc_camera)
target_link_libraries(swarmloc_devices INTERFACE swarmloc_camera)

# swarmloc_camera_sim: the camera's twin (sim/) on the HAL's mock video source, for tests and
# the world simulator; apart from the driver library, which never knows it talks to it.
add_library(swarmloc_camera_sim sim/uvc_camera_sim.cpp)
target_include_directories(swarmloc_camera_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(swarmloc_camera_sim PUBLIC swarmloc_hal swarmloc_hal_mock)
swarmloc_target(swarmloc_camera_sim)
