# The AR.Drone 2.0 emulator: the simulator in real time behind the drone's protocol (issue 5).
# Separate from alight::ardrone so the protocol layer and the driver (and the fuzz targets)
# do not depend on the simulator and the renderer. eval_emulator flies the mission through it
# beside the in-process simulator (`alight eval emulator`), hence the scenario dependency.
alight_add_module(ardrone_sim
  SOURCES emulator.cpp eval_emulator.cpp
  DEPS alight::ardrone alight::sim alight::scenario)
alight_add_test(ardrone_sim_test
  SOURCES emulator_test.cpp
  DEPS alight::ardrone_sim opencv_imgproc)
# One seed flown in real time through the protocol (~30-60 s): labelled, `ctest -LE realtime`
# leaves it out.
alight_add_test(eval_emulator_test
  SOURCES eval_emulator_test.cpp
  DEPS alight::ardrone_sim
  LABELS realtime)
