#pragma once
// A Drone that forwards to another and watches its link, for missions flown over a real link
// (`alight land --drone`, `alight eval emulator`). The mission's abort waits for the drone to
// report "landed", which a silent drone never does; the guard ends the run instead (LinkGone)
// once the link has been lost for give_up_ns. The drone then lands by itself (the driver's REF
// land after 2 s of silence, and the drone's own com watchdog). An optional interrupt flag
// (set from a SIGINT handler) is reported as a lost link, so the mission aborts and lands through
// its normal path.

#include <atomic>
#include <string>

#include "alight/drone/drone.h"

namespace alight {

/// Thrown out of Drone::spin (hence MissionRunner::run) when the link stayed lost too long.
struct LinkGone {
  std::string why;
};

class LinkGuard final : public Drone {
 public:
  LinkGuard(Drone& drone, TimeNs give_up_ns, const std::atomic<bool>* interrupted = nullptr)
      : d_(drone), give_up_ns_(give_up_ns), interrupted_(interrupted) {}

  TimeNs now_ns() const override { return d_.now_ns(); }
  void set_command(const DroneCommand& u) override { d_.set_command(u); }
  void takeoff() override { d_.takeoff(); }
  void land() override { d_.land(); }
  void emergency() override { d_.emergency(); }
  void select_camera(CameraId id) override { d_.select_camera(id); }
  CameraId selected_camera() const override { return d_.selected_camera(); }
  bool lockstep() const override { return d_.lockstep(); }
  /// Forwards; throws LinkGone once the link has been lost for longer than give_up_ns.
  DroneInputs spin(TimeNs dt_ns) override;

 private:
  Drone& d_;
  TimeNs give_up_ns_;
  const std::atomic<bool>* interrupted_;
  TimeNs lost_since_ns_ = -1;
};

}  // namespace alight
