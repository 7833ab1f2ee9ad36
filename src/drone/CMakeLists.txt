alight_add_module(drone SOURCES messages.cpp link_guard.cpp DEPS alight::camera opencv_core)
alight_add_test(drone_test SOURCES link_guard_test.cpp DEPS alight::drone)
