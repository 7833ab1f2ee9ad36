#pragma once
// The seam between the mission and a drone: the built-in simulator and a real AR.Drone 2.0
// implement the same interface, so `alight land` flies both through the same code path.

#include <string>
#include <vector>

#include "alight/drone/messages.h"

namespace alight {

/// What a drone delivered since the last spin.
struct DroneInputs {
  std::vector<NavdataMessage> navdata;  ///< in arrival order
  std::vector<VideoFrame> frames;       ///< in arrival order
  bool link_lost = false;               ///< the drone stopped answering
  std::string link_error;               ///< why, when link_lost
};

class Drone {
 public:
  Drone() = default;
  virtual ~Drone() = default;
  Drone(const Drone&) = delete;
  Drone& operator=(const Drone&) = delete;

  /// The ground station's clock (simulated time for the simulator).
  virtual TimeNs now_ns() const = 0;
  /// Sets the progressive command; the implementation keeps sending it at least every 30 ms.
  virtual void set_command(const DroneCommand& u) = 0;
  virtual void takeoff() = 0;
  virtual void land() = 0;
  virtual void emergency() = 0;
  /// Switches the video stream (only one camera streams at a time; switching takes a while).
  virtual void select_camera(CameraId id) = 0;
  virtual CameraId selected_camera() const = 0;
  /// Advances to now + dt (the simulator steps in lockstep, a real link waits) and returns
  /// what arrived meanwhile.
  virtual DroneInputs spin(TimeNs dt_ns) = 0;
  /// True when time only moves inside spin() (the simulator): the loop may then wait for its own
  /// work without the drone noticing. A real link is never lockstep.
  virtual bool lockstep() const { return false; }
};

}  // namespace alight
