alight_add_module(mission SOURCES mission.cpp runner.cpp perception_pipeline.cpp
  DEPS alight::estimation alight::control alight::camera alight::perception alight::drone alight::slam Threads::Threads)
alight_add_test(mission_test SOURCES mission_test.cpp DEPS alight::mission)
alight_add_test(perception_pipeline_test SOURCES perception_pipeline_test.cpp DEPS alight::mission)
alight_add_test(runner_test SOURCES runner_test.cpp DEPS alight::mission)
