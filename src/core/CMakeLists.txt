alight_add_test(core_test SOURCES stats_test.cpp DEPS alight::core)
