// The controller closes the loop on the simulated drone (truth as the state: control only).
#include "alight/control/pid.h"

#include <gtest/gtest.h>

#include "alight/sim/simulator.h"

namespace alight {
namespace {

ControlState truth_state(const Simulator& sim) {
  ControlState s;
  s.p_world_m = sim.truth().p_world_m;
  s.v_world_mps = sim.truth().v_world_mps;
  s.yaw_rad = sim.truth().attitude_rad.yaw;
  s.yaw_rate_radps = sim.truth().yaw_rate_radps;
  return s;
}

TEST(PositionController, SignsMoveTheDroneTowardTheError) {
  PositionController pid;
  ControlState s;
  s.yaw_rad = 0.0;
  Setpoint ahead{{1.0, 0.0, 0.0}, 0.0};
  DroneCommand u = pid.update(s, ahead, 0.03);
  EXPECT_LT(u.pitch, 0);  // nose down to go forward
  pid.reset();
  Setpoint left{{0.0, 1.0, 0.0}, 0.0};
  u = pid.update(s, left, 0.03);
  EXPECT_LT(u.roll, 0);  // bank left
  pid.reset();
  Setpoint turn_left{{0, 0, 0}, deg2rad(30)};
  u = pid.update(s, turn_left, 0.03);
  EXPECT_LT(u.yaw, 0);  // negative yaw turns left (counter-clockwise)
  pid.reset();
  Setpoint up{{0, 0, 1.0}, 0};
  u = pid.update(s, up, 0.03);
  EXPECT_GT(u.gaz, 0);
  // Facing +y (yaw 90 deg), a target at +y is straight ahead.
  pid.reset();
  s.yaw_rad = deg2rad(90);
  u = pid.update(s, left, 0.03);
  EXPECT_LT(u.pitch, 0);
  EXPECT_NEAR(u.roll, 0.0, 1e-9);
}

TEST(PositionController, CommandsStayInTheUnitBox) {
  PositionController pid;
  ControlState s;
  s.v_world_mps = {-50, 40, -30};
  Setpoint far{{1e3, -1e3, 1e3}, 3.0};
  for (int i = 0; i < 1000; ++i) {
    const DroneCommand u = pid.update(s, far, 0.03);
    for (double v : {u.roll, u.pitch, u.yaw, u.gaz}) EXPECT_LE(std::abs(v), 1.0);
  }
}

// A simulated drone hovering at (0, 0, z), no frames rendered.
SimParams hovering_at(double z_m) {
  SimParams p;
  p.render_frames = false;
  p.start.p_world_m = {0, 0, z_m};
  p.start.flight_state = FlightState::kHovering;
  p.start.on_ground = false;
  return p;
}

// GIVEN a hovering drone WHEN asked to move 1.2 m forward, 0.5 m up and turn 40 deg THEN it
// gets there within 3 cm and 2 deg in 10 s without overshooting by more than 15 cm.
TEST(PositionController, ReachesAWaypointInTheSimulator) {
  Simulator sim(hovering_at(0.5), CameraInfo{}, CameraInfo{}, nullptr);
  PositionController pid;
  Setpoint sp{{1.2, 0.0, 1.0}, deg2rad(40)};
  double max_x = 0;
  for (int i = 0; i < 333; ++i) {
    sim.set_command(pid.update(truth_state(sim), sp, 0.03));
    sim.spin(ms_to_ns(30));
    max_x = std::max(max_x, sim.truth().p_world_m.x());
  }
  EXPECT_LT((sim.truth().p_world_m - sp.p_world_m).norm(), 0.03)
      << (sim.truth().p_world_m - sp.p_world_m).transpose();
  EXPECT_LT(std::abs(rad2deg(wrap_angle(sim.truth().attitude_rad.yaw - sp.yaw_rad))), 2.0);
  EXPECT_LT(max_x, 1.2 + 0.15);
}

// Root-mean-square horizontal distance from a set-point held for 20 s in gusts (truth as the
// state, after the first 2 s), with the default or the final stage's gains.
double hold_rms_m(bool fine, std::uint64_t seed) {
  SimParams p = hovering_at(0.6);
  p.seed = seed;
  p.wind.gust_std_mps = 0.08;  // the top of eval land's range
  Simulator sim(p, CameraInfo{}, CameraInfo{}, nullptr);
  PositionController pid;
  const Setpoint sp{{0.0, 0.0, 0.6}, 0.0};
  double ss = 0.0;
  int n = 0;
  for (int i = 0; i < 667; ++i) {
    sim.set_command(pid.update(truth_state(sim), sp, 0.03, fine));
    sim.spin(ms_to_ns(30));
    if (i >= 67) {
      ss += (sim.truth().p_world_m - sp.p_world_m).head<2>().squaredNorm();
      ++n;
    }
  }
  return std::sqrt(ss / n);
}

// GIVEN gusts WHEN the drone holds a point THEN the final stage's gains keep it closer than the
// framework's (they were raised because the drone drifted off the pad during the descent), and
// they do not make it oscillate.
TEST(PositionController, TheFinalStageGainsHoldTighterInGusts) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const double coarse = hold_rms_m(false, seed), fine = hold_rms_m(true, seed);
    EXPECT_LT(fine, 0.85 * coarse) << "seed " << seed << ": fine " << fine << " m, default " << coarse << " m";
    EXPECT_LT(fine, 0.04) << "seed " << seed;
  }
}

}  // namespace
}  // namespace alight
