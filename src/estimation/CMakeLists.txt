alight_add_module(estimation SOURCES ekf.cpp mount_tilt.cpp DEPS alight::drone alight::camera)
alight_add_test(estimation_test SOURCES ekf_test.cpp mount_tilt_test.cpp DEPS alight::estimation alight::sim)
