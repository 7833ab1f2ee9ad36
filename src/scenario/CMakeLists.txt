alight_add_module(scenario SOURCES sim_landing.cpp eval_land.cpp DEPS alight::mission alight::sim alight::render)
alight_add_test(scenario_test SOURCES sim_landing_test.cpp eval_land_test.cpp DEPS alight::scenario)
