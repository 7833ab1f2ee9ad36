alight_add_module(camera
  SOURCES camera_model.cpp mount.cpp rectifier.cpp calibration.cpp
  DEPS alight::core opencv_core opencv_imgproc opencv_calib3d
  PRIVATE_DEPS yaml-cpp)
alight_add_test(camera_test SOURCES camera_model_test.cpp rectifier_test.cpp calibration_test.cpp DEPS alight::camera)
