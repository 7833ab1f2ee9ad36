#include "alight/perception/eval.h"

#include <gtest/gtest.h>

#include <cmath>

namespace alight::eval {
namespace {

EllipseGeometry E(double cx, double cy, double a, double b) { return {cx, cy, a, b, 0.0}; }

TEST(EllipseMatches, CentreToleranceIsMaxOfFloorAndQuarterMinorAxis) {
  const EllipseGeometry small = E(100, 100, 10, 4);  // 0.25 b = 1 px: the 3 px floor applies
  EXPECT_TRUE(ellipse_matches(small, E(102.9, 100, 10, 4)));
  EXPECT_FALSE(ellipse_matches(small, E(103.1, 100, 10, 4)));
  const EllipseGeometry big = E(100, 100, 60, 40);  // 0.25 b = 10 px
  EXPECT_TRUE(ellipse_matches(big, E(100, 109.9, 60, 40)));
  EXPECT_FALSE(ellipse_matches(big, E(100, 110.1, 60, 40)));
}

TEST(EllipseMatches, AxesWithinQuarterWithOnePixelFloor) {
  const EllipseGeometry t = E(0, 0, 40, 20);
  EXPECT_TRUE(ellipse_matches(t, E(0, 0, 49, 15.5)));
  EXPECT_FALSE(ellipse_matches(t, E(0, 0, 51, 20)));    // a 27.5% too large
  EXPECT_FALSE(ellipse_matches(t, E(0, 0, 40, 14.5)));  // b 27.5% too small
  // The ring's inner edge (0.84 r) is within 25%: a detector must report the outer circle, so
  // PadDetection::ellipse_px is compared, which the detector converts to the outer edge.
  EXPECT_TRUE(ellipse_matches(t, E(0, 0, 0.84 * 40, 0.84 * 20)));
  const EllipseGeometry tiny = E(0, 0, 20, 2);  // 25% of 2 px < 1 px floor
  EXPECT_TRUE(ellipse_matches(tiny, E(0, 0, 20, 2.9)));
  EXPECT_FALSE(ellipse_matches(tiny, E(0, 0, 20, 3.1)));
}

TEST(Associate, NoTruthMakesEveryDetectionFalse) {
  const Association a = associate(std::nullopt, {E(1, 1, 5, 5), E(50, 50, 5, 5)});
  EXPECT_EQ(a.matched, -1);
  EXPECT_TRUE(a.duplicates.empty());
  EXPECT_EQ(a.false_positives, (std::vector<int>{0, 1}));
}

TEST(Associate, NearestMatchingDetectionWinsOthersAreDuplicatesOrFalse) {
  const EllipseGeometry truth = E(100, 100, 30, 20);
  const std::vector<EllipseGeometry> dets = {
      E(300, 80, 30, 20),     // a distractor elsewhere
      E(103, 101, 31, 20),    // matches, 3.2 px off
      E(100.5, 100, 29, 19),  // matches, 0.5 px off: the pad
      E(100, 100, 60, 40),    // at the pad but twice as large: not the pad
  };
  const Association a = associate(truth, dets);
  EXPECT_EQ(a.matched, 2);
  EXPECT_EQ(a.duplicates, (std::vector<int>{1}));
  EXPECT_EQ(a.false_positives, (std::vector<int>{0, 3}));
}

TEST(Associate, MissWhenNothingMatches) {
  const Association a = associate(E(10, 10, 8, 6), {});
  EXPECT_EQ(a.matched, -1);
  EXPECT_TRUE(a.false_positives.empty());
}

TEST(Quantile, InterpolatesAndHandlesEmpty) {
  EXPECT_TRUE(std::isnan(quantile({}, 0.5)));
  EXPECT_DOUBLE_EQ(quantile({3, 1, 2}, 0.5), 2.0);
  EXPECT_DOUBLE_EQ(quantile({1, 2, 3, 4}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile({0, 10}, 0.95), 9.5);
  EXPECT_DOUBLE_EQ(quantile({7}, 0.95), 7.0);
}

TEST(PoseErrors, YawIsModulo180AndNormalIsAnAngle) {
  PadDetection d;
  render::PadTruth t;
  t.distance_m = 2.0;
  t.normal_cam = Eigen::Vector3d(0, -1, 0);
  t.yaw_deg = 89.0;
  d.distance_m = 2.06;
  d.normal_cam = Eigen::Vector3d(0, -std::cos(deg2rad(3.0)), std::sin(deg2rad(3.0)));
  d.yaw_deg = -89.0;  // 2 deg away across the +-90 wrap
  const PoseErrors e = pose_errors(d, t);
  EXPECT_NEAR(e.distance_rel, 0.03, 1e-12);
  EXPECT_NEAR(e.normal_deg, 3.0, 1e-9);
  EXPECT_NEAR(e.yaw_deg, 2.0, 1e-9);
}

TEST(Summary, CountsFalseFramesAndRecallDomain) {
  std::vector<FrameResult> f(4);
  for (auto& r : f) r.rendered = true;
  f[0].pad_visible = true, f[0].minor_px = 10, f[0].view_angle_deg = 40, f[0].detected = true;
  f[1].pad_visible = true, f[1].minor_px = 10, f[1].view_angle_deg = 82,
  f[1].detected = false;  // outside domain
  f[2].pad_visible = true, f[2].minor_px = 6, f[2].view_angle_deg = 20, f[2].detected = false;
  f[3].pad_visible = false, f[3].false_positives = 2;
  const Summary s = summarize(f);
  EXPECT_EQ(s.frames, 4);
  EXPECT_EQ(s.positive_frames, 3);
  EXPECT_DOUBLE_EQ(s.recall_b_ge_8, 1.0);
  EXPECT_DOUBLE_EQ(s.recall_b_5_8, 0.0);
  EXPECT_EQ(s.false_frames, 1);
  EXPECT_DOUBLE_EQ(s.false_positive_frames_rate, 0.25);
  EXPECT_DOUBLE_EQ(s.false_positives_per_frame, 0.5);
  EXPECT_EQ(s.by_view_angle[4].frames, 1);
  EXPECT_EQ(s.by_minor_axis[2].frames, 2);
}

TEST(Summary, CountsNoEllipseMissesVerifiedOnTheTrueRing) {
  std::vector<FrameResult> f(4);
  for (auto& r : f) r.rendered = true, r.pad_visible = true, r.view_angle_deg = 70;
  f[0].minor_px = 6, f[0].miss = MissCause::kNoEllipse, f[0].miss_true_ring_verified = true;
  f[1].minor_px = 6, f[1].miss = MissCause::kNoEllipse;  // the matcher rejects it there too
  f[2].minor_px = 12, f[2].miss = MissCause::kNoEllipse, f[2].miss_true_ring_verified = true;
  f[3].minor_px = 6, f[3].detected = true, f[3].miss_true_ring_verified = true;  // not a miss
  const Summary s = summarize(f);
  EXPECT_EQ(s.no_ellipse_true_ring_verified, 2);
  EXPECT_EQ(s.no_ellipse_true_ring_verified_b_5_8, 1);
}

}  // namespace
}  // namespace alight::eval
