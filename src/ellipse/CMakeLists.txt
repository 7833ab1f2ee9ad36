alight_add_module(ellipse
  SOURCES ellipse.cpp ellifit.cpp edges.cpp contours.cpp detector.cpp
  DEPS alight::core opencv_core opencv_imgproc)
alight_add_test(ellipse_test
  SOURCES ellifit_test.cpp edges_test.cpp contours_test.cpp detector_test.cpp
  DEPS alight::ellipse)
