#pragma once
// `alight land --drone ardrone://HOST[:PORTBASE]`: the mission flown on an AR.Drone 2.0 (or the
// emulator, `alight sim-ardrone`) through the driver. Called from cmd_land.cpp.

#include <string>

#include "alight/mission/runner.h"

namespace alight::cli {

struct LandArdroneArgs {
  std::string url;  ///< ardrone://HOST[:PORTBASE]
  bool json = false, quiet = false;
  bool slam = true;  ///< fuse the monocular SLAM on the forward camera
  /// Non-empty: the flight's raw link traffic is recorded into this folder, in the format of
  /// `alight ardrone record` (ardrone/flight_recording.h), for `alight slam --recording` and
  /// `alight ardrone export`.
  std::string record;
};

/// One line on the SLAM of a finished flight (nothing when it was off).
void print_slam_summary(const RunOutcome& out);
/// Two lines on the control loop's deadline and the perception thread of a finished flight.
void print_loop_summary(const RunOutcome& out);

/// Returns the process exit code: 0 landed, 2 aborted, 3 landed but not (believed) on the pad,
/// 1 unusable input or drone not reachable.
int run_land_ardrone(const LandArdroneArgs& args);

}  // namespace alight::cli
