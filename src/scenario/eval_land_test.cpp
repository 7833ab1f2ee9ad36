// The evaluation's randomised starts: inside the room, at the envelope's distance, and an
// envelope that cannot fit in a scene is refused with its reason.
#include "alight/scenario/eval_land.h"

#include <gtest/gtest.h>

#include <cmath>

namespace alight {
namespace {

render::Scene shipped(const char* name) {
  auto scene = render::load_scene(render::default_scene_path(name));
  EXPECT_TRUE(scene.ok()) << scene.error();
  return std::move(*scene);
}

TEST(EvalLandEnvelope, FitsTheShippedScenesItIsMeantFor) {
  EXPECT_EQ(envelope_fits_scene(Envelope::kPaper, shipped("room")), "");
  EXPECT_EQ(envelope_fits_scene(Envelope::kWide, shipped("room")), "");
  EXPECT_EQ(envelope_fits_scene(Envelope::kWide, shipped("cluttered")), "");
  EXPECT_EQ(envelope_fits_scene(Envelope::kFar, shipped("hall")), "");
  // 3-5 m from the pad in a 6 x 6 m room: at most sqrt(2) * 2.4 = 3.39 m from the centre.
  const std::string e = envelope_fits_scene(Envelope::kFar, shipped("cluttered"));
  EXPECT_NE(e.find("3.39 m"), std::string::npos) << e;
  EXPECT_NE(e.find("hall"), std::string::npos) << e;
}

TEST(EvalLandEnvelope, StartsStayInsideTheRoomAtTheDrawnDistance) {
  // A room whose inner rectangle (0.6 m from the walls) reaches 3.01 m from the pad only at its
  // corners: near the wide envelope's 3 m almost no random direction fits (under 3 % beyond
  // 2.95 m), and the start falls back on the farthest corner's direction.
  render::Scene scene = shipped("room");
  scene.room.min_m.head<2>() = Eigen::Vector2d(-2.73, -2.73);
  scene.room.max_m.head<2>() = Eigen::Vector2d(2.73, 2.73);
  ASSERT_EQ(envelope_fits_scene(Envelope::kWide, scene), "");
  SimLandingConfig base;
  base.scene = std::make_shared<const render::Scene>(scene);
  const Eigen::Vector2d pad = scene.pad->T_world_pad.translation().head<2>();
  int near_the_limit = 0;
  for (std::uint64_t seed = 1; seed <= 300; ++seed) {
    EvalRun d;
    const SimLandingConfig c = eval_run_config(base, Envelope::kWide, seed, false, &d);
    const Eigen::Vector2d start = c.sim.start.p_world_m.head<2>();
    EXPECT_LT(start.cwiseAbs().maxCoeff(), 2.73 - kStartWallMarginM) << "seed " << seed;
    EXPECT_NEAR((start - pad).norm(), d.start_distance_m, 1e-9) << "seed " << seed;
    // The heading looks at the pad, off by the drawn bearing.
    const Eigen::Vector2d to_pad = pad - start;
    const double off =
        wrap_angle(std::atan2(to_pad.y(), to_pad.x()) - c.sim.start.attitude_rad.yaw);
    EXPECT_NEAR(rad2deg(off), d.start_bearing_deg, 1e-6) << "seed " << seed;
    near_the_limit += d.start_distance_m > 2.9;
  }
  EXPECT_GT(near_the_limit, 5);  // the rare directions were exercised
}

}  // namespace
}  // namespace alight
