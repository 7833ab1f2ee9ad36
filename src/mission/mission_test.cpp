// The mission's transitions, one by one, on synthetic inputs.
#include "alight/mission/mission.h"

#include <gtest/gtest.h>

namespace alight {
namespace {

constexpr TimeNs kCycle = 30 * kNsPerMs;

struct Harness {
  Mission mission;
  TimeNs t = 0;
  MissionInputs in;
  explicit Harness(MissionParams p = {}) : mission(std::move(p)) {
    in.navdata_seen = true;
    in.flight_state = FlightState::kHovering;
    in.estimate.p_world_m = {0, 0, 0.5};
  }
  bool follow_altitude = false;  ///< the estimate follows the set-point (a perfect drone)
  MissionOutput step(int cycles = 1) {
    MissionOutput out;
    for (int i = 0; i < cycles; ++i) {
      out = mission.step(in, t);
      if (follow_altitude) {
        in.estimate.p_world_m = mission.setpoint().p_world_m;
        in.estimate.attitude_rad.yaw = mission.setpoint().yaw_rad;
      }
      t += kCycle;
      in.sightings.clear();
    }
    return out;
  }
  /// A pad 1.2 m ahead of a drone at the origin, known to the estimator.
  void pad_ahead() {
    in.estimate.pad_known = true;
    in.estimate.pad_world_m = {1.2, 0.0, 0.14};
    in.estimate.pad_cov = Eigen::Matrix3d::Identity() * 0.02 * 0.02;
    in.estimate.pad_rel_cov = in.estimate.pad_cov;
  }
  /// From the start to the turn toward that pad: a hover step, then enough consistent
  /// forward sightings to confirm it.
  void confirm_pad_ahead() {
    step();
    pad_ahead();
    for (int i = 0; i < 7; ++i) {
      in.sightings.push_back(front_sighting());
      step();
    }
  }
  PadSighting front_sighting(const Eigen::Vector3d& p_cam = {0.0, 0.36, 1.0}) const {
    return {t, CameraId::kFront, p_cam, 0.9, 1.2};
  }
  /// A forward sighting of a pad at p_world (the estimator's world frame) from the estimated pose.
  PadSighting front_sighting_of(const Eigen::Vector3d& p_world) const {
    const CameraMount front = ardrone_mount(CameraId::kFront, MissionParams{}.mount);
    const Eigen::Matrix3d R_wb = rotation_from_rpy(in.estimate.attitude_rad);
    return front_sighting(front.T_body_cam.inverse() *
                          (R_wb.transpose() * (p_world - in.estimate.p_world_m)));
  }
  PadSighting bottom_sighting() const { return {t, CameraId::kBottom, {0, 0, 0.86}, 0.9, 0}; }
};

TEST(Mission, TakesOffThenSettles) {
  Harness h;
  h.in.flight_state = FlightState::kLanded;
  h.in.estimate.p_world_m = {0, 0, 0};
  EXPECT_TRUE(h.step().takeoff);
  EXPECT_EQ(h.mission.state(), MissionState::kTakeoff);
  h.in.flight_state = FlightState::kHovering;
  h.in.estimate.p_world_m = {0, 0, 0.8};
  h.step();
  EXPECT_EQ(h.mission.state(), MissionState::kSettle);
  // Settling commands a descent toward 0.5 m.
  EXPECT_LT(h.step().command.gaz, 0);
}

TEST(Mission, ConfirmsThePadAfterConsistentSightingsAndTurnsToIt) {
  Harness h;
  h.step();  // takeoff -> settle (already hovering)
  ASSERT_EQ(h.mission.state(), MissionState::kSettle);
  h.pad_ahead();
  h.in.estimate.pad_world_m = {1.0, 0.6, 0.14};  // 31 deg to the left
  h.in.sightings.push_back(h.front_sighting_of(h.in.estimate.pad_world_m));
  h.step();
  ASSERT_EQ(h.mission.state(), MissionState::kConfirmFront);
  for (int i = 0; i < 6 && h.mission.state() == MissionState::kConfirmFront; ++i) {
    h.in.sightings.push_back(h.front_sighting_of(h.in.estimate.pad_world_m));
    EXPECT_FALSE(h.step().reset_pad_landmark);
  }
  ASSERT_EQ(h.mission.state(), MissionState::kTurnToPad);
  const MissionOutput out = h.step();
  EXPECT_LT(out.command.yaw, 0);  // turn left (counter-clockwise): negative yaw command
  EXPECT_NEAR(h.mission.setpoint().yaw_rad, std::atan2(0.6, 1.0), 1e-9);
}

TEST(Mission, RestartsTheFiltersPadWhenTheAgreeingSightingsAreElsewhere) {
  // A false detection during the scan put the estimator's pad 3 m off; the true pad's sightings
  // agree with each other, not with it. The mission restarts the landmark instead of waiting for
  // a trust the gated filter never reaches, and turns once the filter has the pad.
  Harness h;
  h.step();
  h.pad_ahead();
  const Eigen::Vector3d true_pad = h.in.estimate.pad_world_m;
  h.in.estimate.pad_world_m = {4.0, -1.5, 0.14};
  bool reset = false;
  for (int i = 0; i < 12 && !reset; ++i) {
    h.in.sightings.push_back(h.front_sighting_of(true_pad));
    reset = h.step().reset_pad_landmark;
    EXPECT_NE(h.mission.state(), MissionState::kTurnToPad);
  }
  ASSERT_TRUE(reset);
  EXPECT_EQ(h.mission.state(), MissionState::kConfirmFront);
  h.in.estimate.pad_world_m = true_pad;  // the filter restarted from the next sighting
  for (int i = 0; i < 3 && h.mission.state() == MissionState::kConfirmFront; ++i) {
    h.in.sightings.push_back(h.front_sighting_of(true_pad));
    EXPECT_FALSE(h.step().reset_pad_landmark);
  }
  EXPECT_EQ(h.mission.state(), MissionState::kTurnToPad);
}

TEST(Mission, InconsistentSightingsAbortWithoutSearch) {
  MissionParams p;
  p.confirm_retries = 0;
  Harness h(p);
  h.step();
  h.pad_ahead();
  h.in.sightings.push_back(h.front_sighting());
  h.step();
  ASSERT_EQ(h.mission.state(), MissionState::kConfirmFront);
  for (int i = 0; i < 300 && h.mission.state() == MissionState::kConfirmFront; ++i) {
    h.in.sightings.push_back(h.front_sighting({(i % 2) ? 0.4 : -0.4, 0.36, 1.0}));
    h.step();
  }
  EXPECT_EQ(h.mission.state(), MissionState::kAbort);
  EXPECT_TRUE(h.mission.aborted());
  EXPECT_TRUE(h.step().land);
}

TEST(Mission, InconsistentSightingsScanOnCloserBeforeGivingUp) {
  Harness h;
  h.follow_altitude = true;
  h.step();
  h.pad_ahead();
  int retries = 0;
  for (int i = 0; i < 20000 && !h.mission.aborted(); ++i) {
    if (h.mission.state() == MissionState::kConfirmFront || i % 20 == 0)
      h.in.sightings.push_back(h.front_sighting({(i % 2) ? 0.4 : -0.4, 0.36, 1.0}));
    const MissionState before = h.mission.state();
    h.step();
    if (before == MissionState::kConfirmFront && h.mission.state() == MissionState::kScan) ++retries;
  }
  EXPECT_EQ(retries, MissionParams{}.confirm_retries);
  EXPECT_TRUE(h.mission.aborted());
  EXPECT_NE(h.mission.abort_reason().find("not consistent"), std::string::npos);
}

TEST(Mission, ScansTheAltitudeThenAbortsWithoutSearch) {
  Harness h;
  h.follow_altitude = true;
  h.step();
  double z_min = 10, z_max = 0;
  double yaw_min = 0, yaw_max = 0, x_min = 0, x_max = 0;
  for (int i = 0; i < 8000 && !h.mission.aborted(); ++i) {
    h.step();
    x_min = std::min(x_min, h.mission.setpoint().p_world_m.x());
    x_max = std::max(x_max, h.mission.setpoint().p_world_m.x());
    z_min = std::min(z_min, h.mission.setpoint().p_world_m.z());
    z_max = std::max(z_max, h.mission.setpoint().p_world_m.z());
    yaw_min = std::min(yaw_min, h.mission.setpoint().yaw_rad);
    yaw_max = std::max(yaw_max, h.mission.setpoint().yaw_rad);
  }
  EXPECT_NEAR(rad2deg(yaw_max), 35.0, 0.5);
  EXPECT_NEAR(rad2deg(yaw_min), -35.0, 0.5);
  EXPECT_TRUE(h.mission.aborted());
  EXPECT_NEAR(z_min, 0.3, 1e-9);
  EXPECT_NEAR(z_max, 1.4, 1e-9);
  // A step back (the pad may be below the view), then forward along the heading in steps.
  EXPECT_NEAR(x_min, -0.4, 1e-9);
  EXPECT_NEAR(x_max, MissionParams{}.scan_forward_m, 1e-6);
  EXPECT_NE(h.mission.abort_reason().find("--search"), std::string::npos);
}

TEST(Mission, ScanStopsWhereThePadComesIntoView) {
  Harness h;
  h.follow_altitude = true;
  h.step();
  for (int i = 0; i < 200 && h.mission.state() != MissionState::kScan; ++i) h.step();
  ASSERT_EQ(h.mission.state(), MissionState::kScan);
  while (h.in.estimate.p_world_m.z() > 0.4) h.step();
  h.in.sightings.push_back(h.front_sighting());
  h.step();
  EXPECT_EQ(h.mission.state(), MissionState::kConfirmFront);
  EXPECT_NEAR(h.mission.setpoint().p_world_m.z(), h.in.estimate.p_world_m.z(), 0.01);
}

TEST(Mission, SearchTurnsInPlaceWhenThePadIsNotInView) {
  MissionParams p;
  p.search = true;
  Harness h(p);
  h.follow_altitude = true;
  h.step();
  MissionOutput out;
  for (int i = 0; i < 3000 && h.mission.state() != MissionState::kSearch; ++i) out = h.step();
  ASSERT_EQ(h.mission.state(), MissionState::kSearch);
  for (int i = 0; i < 20; ++i) out = h.step();
  EXPECT_GT(std::abs(out.command.yaw), 0.05);
  // High first (pads 2.2-4 m away), then low (0.9-2.5 m): the forward camera's view is narrow.
  EXPECT_NEAR(h.mission.setpoint().p_world_m.z(), p.approach_altitude_m, 1e-9);
  h.step(static_cast<int>(0.5 * p.search_timeout_s / 0.03));
  ASSERT_EQ(h.mission.state(), MissionState::kSearch);
  EXPECT_NEAR(h.mission.setpoint().p_world_m.z(), p.settle_altitude_m, 1e-9);
}

// GIVEN a SLAM without a map WHEN the mission faces the pad THEN it sways sideways (to the left
// of the pad's bearing, facing the pad) by map_init_sway_m and back before the approach; with a
// map it flies straight on.
TEST(Mission, SwaysSidewaysForTheSlamMapBeforeTheApproach) {
  MissionParams params;
  params.map_init_sway_m = 0.35;
  for (const bool needed : {true, false}) {
    Harness h(params);
    h.follow_altitude = true;  // a perfect drone: the estimate follows the set-point
    h.in.slam_map_needed = needed;
    h.confirm_pad_ahead();
    ASSERT_EQ(h.mission.state(), MissionState::kTurnToPad);
    h.step(20);
    if (!needed) {
      EXPECT_EQ(h.mission.state(), MissionState::kApproach);
      continue;
    }
    ASSERT_EQ(h.mission.state(), MissionState::kInitMap);
    double max_left = 0.0, min_x = 1e9, max_x = -1e9;
    for (int i = 0; i < 1000 && h.mission.state() == MissionState::kInitMap; ++i) {
      h.step();
      if (h.mission.state() != MissionState::kInitMap) break;
      max_left = std::max(max_left, h.mission.setpoint().p_world_m.y());
      min_x = std::min(min_x, h.mission.setpoint().p_world_m.x());
      max_x = std::max(max_x, h.mission.setpoint().p_world_m.x());
      // Facing the pad all along (while swaying, the pad's bearing turns).
      const Eigen::Vector2d rel = h.in.estimate.pad_world_m.head<2>() - h.mission.setpoint().p_world_m.head<2>();
      EXPECT_NEAR(h.mission.setpoint().yaw_rad, std::atan2(rel.y(), rel.x()), 0.01);  // (one cycle behind)
    }
    ASSERT_EQ(h.mission.state(), MissionState::kApproach);
    EXPECT_NEAR(max_left, params.map_init_sway_m, 1e-6);  // out to the left (+y) ...
    EXPECT_LT(std::abs(min_x), 1e-9);  // ... square to the pad's bearing (+x)
    EXPECT_LT(std::abs(max_x), 1e-9);
    EXPECT_NEAR(h.mission.setpoint().p_world_m.x(), 1.2 + 0.057, 1e-6);  // then the approach
  }
}

// GIVEN the approach's estimate 3.5 cm from the target (within the fallback tolerance, not the
// tolerance), WHEN it stays there, THEN the approach goes on until approach_fallback_s has
// passed, and an estimate 1 cm from the target ends it after 0.2 s.
TEST(Mission, ApproachEndsWithinTheToleranceOrAfterSettlingNearIt) {
  const MissionParams p;
  ASSERT_GT(0.035, p.approach_tolerance_m);
  ASSERT_LT(0.035, p.approach_fallback_tolerance_m);
  ASSERT_LT(0.01, p.approach_tolerance_m);
  for (const double off_m : {0.035, 0.01}) {
    Harness h(p);
    h.confirm_pad_ahead();
    h.step(20);
    ASSERT_EQ(h.mission.state(), MissionState::kApproach);
    h.in.estimate.p_world_m = {1.257 - off_m, 0.0, 1.0};
    int cycles = 0;
    while (h.mission.state() == MissionState::kApproach && cycles < 400) {
      h.step();
      ++cycles;
    }
    ASSERT_EQ(h.mission.state(), MissionState::kSwitchToBottom) << off_m;
    const double s = cycles * 0.03;
    if (off_m > p.approach_tolerance_m) {
      EXPECT_NEAR(s, p.approach_fallback_s, 0.07);
    } else {
      EXPECT_NEAR(s, 0.2, 0.07);
    }
  }
}

TEST(MissionParams, RejectsAFallbackToleranceBelowTheApproachTolerance) {
  MissionParams p;
  EXPECT_EQ(p.validate(), "");
  p.approach_fallback_tolerance_m = 0.5 * p.approach_tolerance_m;
  EXPECT_NE(p.validate(), "");
  p = MissionParams{};
  p.approach_fallback_s = 0;
  EXPECT_NE(p.validate(), "");
}

// Drives the mission from the approach to the ground.
TEST(Mission, ApproachSwitchCentreDescendLand) {
  Harness h;
  h.step();
  h.pad_ahead();
  h.in.sightings.push_back(h.front_sighting());
  h.step();
  for (int i = 0; i < 6; ++i) {
    h.in.sightings.push_back(h.front_sighting());
    h.step();
  }
  ASSERT_EQ(h.mission.state(), MissionState::kTurnToPad);
  h.step(20);  // already facing the pad
  ASSERT_EQ(h.mission.state(), MissionState::kApproach);
  // The target puts the bottom camera (0.057 m behind the centre) over the pad at 1 m.
  EXPECT_NEAR(h.mission.setpoint().p_world_m.x(), 1.2 + 0.057, 1e-9);
  EXPECT_NEAR(h.mission.setpoint().p_world_m.z(), 1.0, 1e-9);
  EXPECT_LT(h.step().command.pitch, 0);  // forward
  h.in.estimate.p_world_m = {1.257, 0.0, 1.0};
  h.step(10);
  ASSERT_EQ(h.mission.state(), MissionState::kSwitchToBottom);
  EXPECT_EQ(h.step().select_camera, CameraId::kBottom);
  h.in.streaming_camera = CameraId::kBottom;
  h.in.last_frame_capture_ns = h.t;
  h.step();
  ASSERT_EQ(h.mission.state(), MissionState::kAcquireBottom);
  h.in.sightings.push_back(h.bottom_sighting());
  EXPECT_TRUE(h.step().reset_pad_landmark);
  ASSERT_EQ(h.mission.state(), MissionState::kCenter);
  for (int i = 0; i < 60; ++i) {
    h.in.sightings.push_back(h.bottom_sighting());
    h.step();
  }
  ASSERT_EQ(h.mission.state(), MissionState::kDescend);
  EXPECT_NEAR(h.mission.setpoint().p_world_m.z(), 0.14 + 0.45, 1e-9);
  h.in.estimate.p_world_m.z() = 0.59;
  for (int i = 0; i < 40; ++i) {
    h.in.sightings.push_back(h.bottom_sighting());
    h.step();
  }
  ASSERT_EQ(h.mission.state(), MissionState::kLand);
  EXPECT_TRUE(h.step().land);
  h.in.flight_state = FlightState::kLanded;
  h.step();
  EXPECT_EQ(h.mission.state(), MissionState::kLanded);
  EXPECT_TRUE(h.step().done);
  EXPECT_FALSE(h.mission.aborted());
  // Every transition has a reason.
  for (const auto& tr : h.mission.transitions()) EXPECT_FALSE(tr.reason.empty());
}

// From the start to the target, 1 m above the pad, the bottom camera streaming.
void arrive_over_the_target(Harness& h) {
  h.confirm_pad_ahead();
  h.step(20);
  h.in.estimate.p_world_m = {1.257, 0.0, 1.0};
  h.step(10);
  h.in.streaming_camera = CameraId::kBottom;
  h.in.last_frame_capture_ns = h.t;
  h.step(2);
  ASSERT_EQ(h.mission.state(), MissionState::kAcquireBottom);
}

TEST(Mission, RecoversByClimbingWhenThePadIsNotBelow) {
  MissionParams p;
  p.false_target_retries = 0;  // (the search for another pad: the next test)
  Harness h(p);
  arrive_over_the_target(h);
  h.step(60);  // nothing below
  ASSERT_EQ(h.mission.state(), MissionState::kRecoverClimb);
  EXPECT_GT(h.step().command.gaz, 0);  // climbing
  EXPECT_NEAR(h.mission.setpoint().p_world_m.z(), 1.6, 1e-9);
  h.in.estimate.p_world_m.z() = 1.6;
  h.step(40);
  ASSERT_EQ(h.mission.state(), MissionState::kRecoverSearch);
  // The first ring of legs at the search radius, then the second one twice as far out.
  double farthest = 0;
  for (int i = 0; i < 4 * 84; ++i) {
    h.step();
    farthest = std::max(farthest, (h.mission.setpoint().p_world_m.head<2>() - Eigen::Vector2d(1.257, 0.0)).norm());
  }
  EXPECT_EQ(h.mission.state(), MissionState::kRecoverSearch);
  for (int i = 0; i < 4 * 84 && h.mission.state() == MissionState::kRecoverSearch; ++i) {
    h.step();
    farthest = std::max(farthest, (h.mission.setpoint().p_world_m.head<2>() - Eigen::Vector2d(1.257, 0.0)).norm());
  }
  EXPECT_GT(farthest, 1.9 * MissionParams{}.recover_search_radius_m);
  EXPECT_EQ(h.mission.state(), MissionState::kAbort);
  EXPECT_EQ(h.mission.abort_reason(), "pad lost and not found again");
}

// From the start to the end of the recovery's search without any bottom sighting.
void fly_to_a_target_without_a_pad(Harness& h) {
  arrive_over_the_target(h);
  h.step(60);
  ASSERT_EQ(h.mission.state(), MissionState::kRecoverClimb);
  h.in.estimate.p_world_m.z() = 1.6;
  h.step(40);
  ASSERT_EQ(h.mission.state(), MissionState::kRecoverSearch);
  for (int i = 0; i < 8 * 84 && h.mission.state() == MissionState::kRecoverSearch; ++i) h.step();
}

TEST(Mission, ATargetWithoutAPadBelowWasAFalseSightingAndTheSearchGoesOn) {
  // GIVEN a confirmed "pad" that the bottom camera never saw, not even after climbing and
  // searching around it (a ring with another letter, seen by the forward camera)
  Harness h;
  fly_to_a_target_without_a_pad(h);
  // THEN the mission turns in place on the forward camera, first at the approach altitude
  ASSERT_EQ(h.mission.state(), MissionState::kSearch);
  EXPECT_FALSE(h.mission.aborted());
  const MissionTransition& tr = h.mission.transitions().back();
  EXPECT_NE(tr.reason.find("something else"), std::string::npos) << tr.reason;
  h.step();
  EXPECT_NEAR(h.mission.setpoint().p_world_m.z(), MissionParams{}.approach_altitude_m, 1e-9);
  // ... forward sightings of that place are ignored, and not fused ...
  h.in.estimate.p_world_m = {1.257, 0.0, 0.5};
  h.in.streaming_camera = CameraId::kFront;
  h.in.sightings.push_back(h.front_sighting_of({1.2 + 0.2, 0.1, 0.14}));
  MissionOutput out = h.step();
  ASSERT_EQ(out.ignored_sightings.size(), 1u);
  EXPECT_EQ(h.mission.state(), MissionState::kSearch);
  // ... and a sighting elsewhere starts a new confirmation
  h.in.sightings.push_back(h.front_sighting_of({3.0, -1.0, 0.14}));
  out = h.step();
  EXPECT_TRUE(out.ignored_sightings.empty());
  EXPECT_EQ(h.mission.state(), MissionState::kConfirmFront);
}

TEST(Mission, APadTheBottomCameraSawAndLostIsNoFalseTarget) {
  Harness h;
  arrive_over_the_target(h);
  h.in.sightings.push_back(h.bottom_sighting());
  h.step();
  ASSERT_EQ(h.mission.state(), MissionState::kCenter);
  h.step(100);  // lost
  ASSERT_EQ(h.mission.state(), MissionState::kRecoverClimb);
  h.in.estimate.p_world_m.z() = 1.6;
  h.step(40);
  for (int i = 0; i < 8 * 84 && h.mission.state() == MissionState::kRecoverSearch; ++i) h.step();
  EXPECT_EQ(h.mission.state(), MissionState::kAbort);
  EXPECT_EQ(h.mission.abort_reason(), "pad lost and not found again");
}

TEST(Mission, LinkLossAbortsAndLands) {
  Harness h;
  h.step();
  h.in.link_lost = true;
  const MissionOutput out = h.step();
  EXPECT_EQ(h.mission.state(), MissionState::kAbort);
  EXPECT_TRUE(out.land);
}

}  // namespace
}  // namespace alight
