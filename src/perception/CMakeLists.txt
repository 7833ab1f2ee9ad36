alight_add_module(perception SOURCES pad_detector.cpp eval.cpp photo_eval.cpp
  DEPS alight::camera alight::ellipse alight::landpad alight::pose alight::render opencv_imgproc
  PRIVATE_DEPS opencv_imgcodecs opencv_ximgproc yaml-cpp)
alight_add_test(perception_test SOURCES eval_test.cpp pad_detector_test.cpp photo_eval_test.cpp DEPS alight::perception)
