alight_add_module(sim SOURCES flight_model.cpp simulator.cpp script.cpp recording.cpp rendered_scene.cpp
  DEPS alight::drone alight::camera alight::render opencv_imgproc opencv_imgcodecs
  PRIVATE_DEPS yaml-cpp alight::ardrone)
alight_add_test(sim_test SOURCES flight_model_test.cpp simulator_test.cpp script_test.cpp recording_test.cpp DEPS alight::sim)
