// The runner's control-thread priority: raised for a real-time link when the system allows it,
// never for the lockstep simulator, and restored after the flight.
#include "alight/mission/runner.h"

#include <gtest/gtest.h>

#include "alight/camera/camera_model.h"
#include "alight/core/thread_priority.h"

namespace alight {
namespace {

/// A drone that never answers; its clock advances by what spin() is asked.
class SilentDrone final : public Drone {
 public:
  explicit SilentDrone(bool lockstep) : lockstep_(lockstep) {}
  TimeNs now_ns() const override { return t_; }
  void set_command(const DroneCommand&) override {}
  void takeoff() override {}
  void land() override {}
  void emergency() override {}
  void select_camera(CameraId) override {}
  CameraId selected_camera() const override { return CameraId::kFront; }
  DroneInputs spin(TimeNs dt_ns) override {
    t_ += dt_ns;
    return {};
  }
  bool lockstep() const override { return lockstep_; }

 private:
  bool lockstep_;
  TimeNs t_ = 0;
};

/// The control thread's nice value seen in every cycle of a short run.
std::vector<int> nice_during_run(Drone& drone) {
  const CameraInfo front = *load_camera_info(default_calibration_path(CameraId::kFront));
  const CameraInfo bottom = *load_camera_info(default_calibration_path(CameraId::kBottom));
  RunnerParams p;
  p.use_slam = false;
  p.max_duration_s = 0.2;
  MissionRunner runner(drone, front, bottom, p);
  std::vector<int> seen;
  runner.on_cycle = [&](const CycleRecord&) { seen.push_back(this_thread_nice()); };
  runner.run();
  return seen;
}

// GIVEN a real-time link and a process allowed to raise priorities WHEN a flight runs THEN its
// control cycles run 10 nice levels higher, and the thread's priority is back afterwards.
TEST(MissionRunner, RaisesTheControlThreadsPriorityOnARealTimeLink) {
  const int before = this_thread_nice();
  if (before <= -20 || !set_this_thread_nice(before - 1)) GTEST_SKIP() << "no permission to raise priorities";
  ASSERT_TRUE(set_this_thread_nice(before));
  SilentDrone drone(/*lockstep=*/false);
  const std::vector<int> seen = nice_during_run(drone);
  ASSERT_FALSE(seen.empty());
  for (int n : seen) EXPECT_EQ(n, std::max(before - 10, -20));
  EXPECT_EQ(this_thread_nice(), before);
}

// GIVEN the lockstep simulator WHEN a flight runs THEN the priority is left alone (simulated time
// does not wait for the machine).
TEST(MissionRunner, LeavesThePriorityAloneInLockstep) {
  const int before = this_thread_nice();
  SilentDrone drone(/*lockstep=*/true);
  const std::vector<int> seen = nice_during_run(drone);
  ASSERT_FALSE(seen.empty());
  for (int n : seen) EXPECT_EQ(n, before);
}

}  // namespace
}  // namespace alight
