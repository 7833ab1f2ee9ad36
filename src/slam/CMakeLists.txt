# Monocular keyframe SLAM on the forward camera with the metric scale from navdata (issue 6).
find_package(Ceres 2.1 REQUIRED GLOBAL)
find_package(Threads REQUIRED GLOBAL)
alight_add_module(slam SOURCES slam.cpp map.cpp geometry.cpp bundle_adjustment.cpp scale_estimator.cpp
                               navdata_odometry.cpp
  DEPS alight::drone alight::camera opencv_core opencv_imgproc opencv_features2d opencv_video opencv_calib3d
  PRIVATE_DEPS Ceres::ceres Threads::Threads)
alight_add_test(slam_test SOURCES scale_estimator_test.cpp geometry_test.cpp slam_test.cpp
  DEPS alight::slam alight::render alight::sim Ceres::ceres)
