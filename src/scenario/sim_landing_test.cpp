// Scenario tests: whole missions in the simulator, GIVEN a start, WHEN the mission runs, THEN it
// lands within a bound (or aborts safely).
#include "alight/scenario/sim_landing.h"

#include <gtest/gtest.h>

#include <cmath>

namespace alight {
namespace {

struct World {
  std::shared_ptr<const render::Scene> scene;
  CameraInfo front, bottom;
};

const World& world() {
  static const World instance = [] {
    World w;
    auto scene = render::load_scene(render::default_scene_path("room"));
    EXPECT_TRUE(scene.ok()) << scene.error();
    w.scene = std::make_shared<const render::Scene>(std::move(*scene));
    w.front = *load_camera_info(default_calibration_path(CameraId::kFront));
    w.bottom = *load_camera_info(default_calibration_path(CameraId::kBottom));
    return w;
  }();
  return instance;
}

TEST(SimLanding, PaperSetupLandsOnThePad) {
  const World& w = world();
  SimLandingConfig c = paper_setup(w.scene, w.front, w.bottom, 1);
  const SimLandingResult r = fly_sim_landing(c);
  EXPECT_TRUE(r.landed) << r.abort_reason;
  EXPECT_TRUE(r.on_pad);
  EXPECT_LT(r.landing_error_m, 0.06);
  EXPECT_GE(r.approach_error_m, 0.0);
  EXPECT_GE(r.approach_estimate_error_m, 0.0);
  EXPECT_LT(r.approach_estimate_error_m, 0.05);
  // The pad left the forward view on the way (the camera looks ahead, the target is above the
  // pad), well after the start 1.2 m away and before the target.
  EXPECT_GE(r.last_sighting_estimate_error_m, 0.0);
  EXPECT_LT(r.last_sighting_estimate_error_m, 0.05);
  EXPECT_GT(r.blind_distance_m, 0.2);
  EXPECT_LT(r.blind_distance_m, 1.2);
  // The SLAM tracked the approach: its scale as fused, and its own estimate, are measured against
  // the truth's over the approach's last 0.3 m (a wrong map-to-truth pairing shows as tens of %).
  ASSERT_TRUE(std::isfinite(r.approach_slam_scale_error));
  EXPECT_LT(std::abs(r.approach_slam_scale_error), 0.08);
  EXPECT_LT(std::abs(r.approach_slam_own_scale_error), 0.15);  // (seed 2: -8 %; the fused one -3 %)
  // (The 30 ms deadline is wall-clock: measured by `alight eval land`, not asserted here.)
  EXPECT_GT(r.outcome.cycles, 100);
}

// The forward camera mounted off its nominal mount (a tilt and a roll about its own axes): the
// runner measures both from the pad's normal on the way, and the flight still lands on the pad.
TEST(SimLanding, TheForwardCamerasTiltAndRollAreMeasuredFromThePad) {
  const World& w = world();
  SimLandingConfig c = paper_setup(w.scene, w.front, w.bottom, 1);
  const Eigen::Vector3d truth(deg2rad(1.0), 0.0, deg2rad(-1.0));  // camera x (tilt), y, z (roll)
  c.sim.mount.front_misalignment_rad = truth;
  const SimLandingResult r = fly_sim_landing(c);
  EXPECT_TRUE(r.on_pad) << r.abort_reason;
  ASSERT_TRUE(r.outcome.front_tilt_rad.has_value());
  const Eigen::Vector3d est = *r.outcome.front_tilt_rad;
  EXPECT_NEAR(rad2deg(est.x()), rad2deg(truth.x()), 0.3);  // (measured 0.90 deg)
  EXPECT_NEAR(rad2deg(est.z()), rad2deg(truth.z()), 0.3);  // (measured -1.01 deg)
  EXPECT_EQ(est.y(), 0.0);  // (the turn about the vertical is not observable this way)
  // Mounted exactly, the same flight measures no tilt worth the name.
  SimLandingConfig exact = paper_setup(w.scene, w.front, w.bottom, 1);
  const SimLandingResult e = fly_sim_landing(exact);
  ASSERT_TRUE(e.outcome.front_tilt_rad.has_value());
  EXPECT_LT(std::abs(rad2deg(e.outcome.front_tilt_rad->x())), 0.3);  // (measured -0.07 deg)
  EXPECT_LT(std::abs(rad2deg(e.outcome.front_tilt_rad->z())), 0.3);  // (0.01 deg)
}

// The navigation error compares the estimator's frame (the drone's start heading) with the world:
// from a start that faces +y, an error in that rotation would show as ~10 cm.
TEST(SimLanding, ApproachNavigationErrorIsMeasuredInTheWorldFrame) {
  const World& w = world();
  SimLandingConfig c = paper_setup(w.scene, w.front, w.bottom, 3);
  const Eigen::Vector3d pad = c.scene->pad->T_world_pad.translation();
  c.sim.start.p_world_m = {pad.x(), pad.y() - 1.2, 0.0};
  c.sim.start.attitude_rad.yaw = kPi / 2;
  const SimLandingResult r = fly_sim_landing(c);
  EXPECT_TRUE(r.on_pad) << r.abort_reason;
  ASSERT_GE(r.approach_estimate_error_m, 0.0);
  EXPECT_LT(r.approach_estimate_error_m, 0.05);
}

TEST(SimLanding, NoPadInViewAbortsSafely) {
  const World& w = world();
  SimLandingConfig c = paper_setup(w.scene, w.front, w.bottom, 2);
  // Facing away from the pad, without --search.
  c.sim.start.attitude_rad.yaw = kPi;
  const SimLandingResult r = fly_sim_landing(c);
  EXPECT_FALSE(r.landed);
  EXPECT_TRUE(r.aborted);
  EXPECT_FALSE(r.abort_reason.empty());
  EXPECT_FALSE(r.on_pad);
}

}  // namespace
}  // namespace alight
