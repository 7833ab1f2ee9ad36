// Scenario tests: whole missions in the simulator, GIVEN a start, WHEN the mission runs, THEN it
// lands within a bound (or aborts safely).
#include "alight/scenario/sim_landing.h"

#include <gtest/gtest.h>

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
  // (The 30 ms deadline is wall-clock: measured by `alight eval land`, not asserted here.)
  EXPECT_GT(r.outcome.cycles, 100);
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
