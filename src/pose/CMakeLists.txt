alight_add_module(pose
  SOURCES circle_pose.cpp disambiguation.cpp travel.cpp
  DEPS alight::core alight::camera)
alight_add_test(pose_test SOURCES circle_pose_test.cpp travel_test.cpp DEPS alight::pose)
