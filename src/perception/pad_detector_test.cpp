#include "alight/perception/pad_detector.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>

#include "../landpad/render_test_util.h"
#include "alight/perception/eval.h"
#include "alight/render/scene.h"

namespace alight {
namespace {

// The forward camera of a level drone (OpenCV frame: x right, y down, z forward) looking at a
// marker lying on the floor ahead, far and at a grazing angle: its outer circle's image has a
// minor semi-axis of 5-8 px (issue 2's small bin). Pinhole camera with the AR.Drone 2.0 forward
// camera's matrix and no distortion, so the truth is the exact projected circle.
CameraInfo small_camera() {
  CameraInfo c;
  c.camera_name = "front_pinhole";
  c.width = 640;
  c.height = 360;
  c.fx = 569.883, c.fy = 568.007, c.cx = 331.403, c.cy = 135.879;
  return c;
}

struct View {
  Eigen::Matrix3d R_cam_pad;
  Eigen::Vector3d p_pad_in_cam_m;
};

// Pad centre `ahead_m` in front of the camera and `below_m` below it (floor: pad z is camera -y),
// `lateral_m` to the right, pad yaw `yaw_deg` about its normal.
View floor_view(double ahead_m, double below_m, double lateral_m, double yaw_deg) {
  const double y = deg2rad(yaw_deg);
  const Eigen::Vector3d x0(1, 0, 0), y0(0, 0, 1), up(0, -1, 0);  // pad axes at yaw 0
  View v;
  v.R_cam_pad.col(0) = std::cos(y) * x0 + std::sin(y) * y0;
  v.R_cam_pad.col(1) = -std::sin(y) * x0 + std::cos(y) * y0;
  v.R_cam_pad.col(2) = up;
  v.p_pad_in_cam_m = Eigen::Vector3d(lateral_m, below_m, ahead_m);
  return v;
}

// Renders the view with `design`, blurred and noisy like the eval's frames; the true outer
// circle in *truth.
cv::Mat render_view(const CameraInfo& cam, const View& v, const test::PadDesign& design,
                    unsigned seed, EllipseGeometry* truth) {
  test::RenderOptions o;
  o.supersampling = 4;
  o.noise_sigma = 2.0;
  o.seed = seed;
  cv::Mat img = test::render_pad(cam.K(), v.R_cam_pad, v.p_pad_in_cam_m, 0.135, design, o);
  cv::GaussianBlur(img, img, cv::Size(0, 0), 0.6);
  const auto g = ellipse_from_conic(project_circle(cam.K(), v.R_cam_pad, v.p_pad_in_cam_m, 0.135));
  if (g && truth) *truth = *g;
  return img;
}

// Views at 76 deg from the pad's normal (b = 5.6-7.0 px, a = 23-29 px), five yaws at three
// distances; a hit is a detection matching the pad's outer circle (the eval's tolerance).
// Returns the hits, and the misses' descriptions in *missed.
int small_pad_hits(const PadDetectorParams& params, std::string* missed) {
  const CameraInfo cam = small_camera();
  PadDetector det(cam, CameraId::kFront, params);
  DetectContext ctx;
  ctx.attitude = EulerRpy{};
  int found = 0;
  for (const double ahead : {2.6, 3.0, 3.4}) {
    for (const double yaw : {0.0, 35.0, 70.0, 105.0, 140.0}) {
      const View v = floor_view(ahead, 0.25 * ahead, 0.08 * (yaw / 35.0 - 2.0), yaw);
      EllipseGeometry truth;
      const cv::Mat img =
          render_view(cam, v, test::design_landpad, unsigned(ahead * 10 + yaw), &truth);
      EXPECT_GE(truth.b, 5.0) << ahead;
      EXPECT_LT(truth.b, 8.0) << ahead;
      const DetectResult r = det.detect(img, ctx);
      bool hit = false;
      for (const PadDetection& d : r.detections) hit |= eval::ellipse_matches(truth, d.ellipse_px);
      found += hit;
      if (!hit && missed)
        *missed += fmt::format(" (ahead {} m, yaw {} deg, b {:.1f} px)", ahead, yaw, truth.b);
    }
  }
  return found;
}

// Grazing views of the pad on the floor (74-78 deg, b = 12-19 px): the ring's black band is 2-3 px
// thin across the minor axis, where the gradients of its two edges overlap and push both detected
// edges away from the band. Mean normal error (deg) and mean |distance error| (relative) of the
// detections, and how many came from the band's midline (PadDetectorParams::ring_midline_pose).
double normal_error_deg(const PadDetection& d, const View& v) {
  return rad2deg(std::acos(std::clamp(d.normal_cam.dot(v.R_cam_pad.col(2)), -1.0, 1.0)));
}
double distance_error_rel(const PadDetection& d, const View& v) {
  return d.distance_m / v.p_pad_in_cam_m.norm() - 1.0;
}

struct GrazingPose {
  double normal_deg = 0, distance_rel = 0;
  int detected = 0, from_midline = 0, views = 0;
};
GrazingPose grazing_pose_errors(bool midline) {
  const CameraInfo cam = small_camera();
  PadDetectorParams params;
  params.ring_midline_pose = midline;
  PadDetector det(cam, CameraId::kFront, params);
  DetectContext ctx;
  ctx.attitude = EulerRpy{};
  GrazingPose g;
  for (const double ahead : {1.1, 1.2, 1.3, 1.4}) {
    for (const double yaw : {0.0, 30.0, 60.0, 90.0}) {
      const View v = floor_view(ahead, 0.3, 0.1, yaw);
      const cv::Mat img =
          render_view(cam, v, test::design_landpad, unsigned(ahead * 10 + yaw), nullptr);
      ++g.views;
      const DetectResult r = det.detect(img, ctx);
      if (r.detections.empty()) continue;
      const PadDetection& d = r.detections.front();
      ++g.detected;
      g.from_midline += d.pose_from_ring_midline;
      g.normal_deg += normal_error_deg(d, v);
      g.distance_rel += std::abs(distance_error_rel(d, v));
    }
  }
  g.normal_deg /= std::max(1, g.detected);
  g.distance_rel /= std::max(1, g.detected);
  return g;
}

TEST(PadDetectorPose, TheRingBandsMidlineRemovesTheThinBandsBias) {
  const GrazingPose edge = grazing_pose_errors(false), mid = grazing_pose_errors(true);
  std::printf(
      "outer edge: normal %.2f deg, distance %.2f %%; band midline: %.2f deg, %.2f %% (%d of %d)\n",
      edge.normal_deg, 100 * edge.distance_rel, mid.normal_deg, 100 * mid.distance_rel,
      mid.from_midline, mid.detected);
  EXPECT_EQ(edge.detected, edge.views);
  EXPECT_EQ(mid.detected, mid.views);
  EXPECT_GE(mid.from_midline, mid.detected * 3 / 4);
  EXPECT_GT(edge.normal_deg, 0.3);  // the bias this removes
  EXPECT_LT(mid.normal_deg, 0.5 * edge.normal_deg);
  EXPECT_LT(mid.distance_rel, edge.distance_rel);
}

// Something dark lying over a stretch of the ring (here a bar across its far side, the H left
// free): the band's middle along those rays is pulled outward; the fit drops them and the pose
// stays that of the pad.
TEST(PadDetectorPose, AnObjectOverPartOfTheRingDoesNotMoveThePose) {
  const CameraInfo cam = small_camera();
  PadDetector det(cam, CameraId::kFront, PadDetectorParams{});
  DetectContext ctx;
  ctx.attitude = EulerRpy{};
  int checked = 0;
  for (const double yaw : {0.0, 45.0, 90.0}) {
    const View v = floor_view(1.2, 0.35, 0.0, yaw);
    EllipseGeometry truth;
    cv::Mat img = render_view(cam, v, test::design_landpad, unsigned(31 + yaw), &truth);
    // A dark bar over the ring's far side (image top), 1.2 b wide around the minor axis' end,
    // reaching 0.35 b beyond the ring.
    const cv::Point2d top(truth.cx, truth.cy - truth.b);
    cv::rectangle(img, cv::Point2d(top.x - 0.15 * truth.a, top.y - 0.35 * truth.b),
                  cv::Point2d(top.x + 0.15 * truth.a, top.y + 0.02 * truth.b), cv::Scalar(40),
                  cv::FILLED);
    const DetectResult r = det.detect(img, ctx);
    ASSERT_FALSE(r.detections.empty()) << yaw;
    const PadDetection& d = r.detections.front();
    EXPECT_TRUE(d.pose_from_ring_midline) << yaw;
    const double normal_deg = normal_error_deg(d, v), distance_rel = distance_error_rel(d, v);
    std::printf("yaw %.0f: normal %.2f deg, distance %+.2f %%\n", yaw, normal_deg,
                100 * distance_rel);
    // (Without the fit's outlier round: 0.25 deg and +0.4 %; with it 0.03 deg and +0.1 %.)
    EXPECT_LT(normal_deg, 0.12) << yaw;
    EXPECT_LT(std::abs(distance_rel), 0.0025) << yaw;
    ++checked;
  }
  EXPECT_EQ(checked, 3);
}

// The eval's world (the cluttered scene, the shipped calibrations) for cfg's sweep.
std::optional<eval::SweepWorld> cluttered_world(const eval::SweepConfig& cfg, std::string* error) {
  auto scene = render::load_scene(render::default_scene_path("cluttered"));
  const auto front = load_camera_info(default_calibration_path(CameraId::kFront));
  const auto bottom = load_camera_info(default_calibration_path(CameraId::kBottom));
  if (!scene.ok() || !front.ok() || !bottom.ok()) {
    *error = !scene.ok() ? scene.error() : !front.ok() ? front.error() : bottom.error();
    return std::nullopt;
  }
  return eval::make_world(std::move(*scene), *front, *bottom, cfg.params, error);
}

// The small bin of issue 2 (5 <= b < 8 px), end to end: most of these pads are found and
// verified. (Here the single pass already finds 7 of them: the ellipse detector's own test
// FindsSmallThinRingOfAnObliquePad covers the second pass's contour proposals; the cascade's
// pad-keyed regions bring the 8 of the contour proposals to 11.)
TEST(PadDetectorSmall, FindsPadsWithMinorSemiAxisFiveToEightPixels) {
  PadDetectorParams single;
  single.ellipse.refine_upsample = 0;
  const int without = small_pad_hits(single, nullptr);
  std::string missed;
  const int with = small_pad_hits(PadDetectorParams{}, &missed);
  EXPECT_GE(with, 11) << "of 15; missed:" << missed;
  EXPECT_GE(with, without) << "the second pass lost pads";
}

// The eval's small pads (5 <= b < 8 px, view <= 80 deg) on the first 400 frames of `alight eval
// detect --seed 3`, where most misses are blurred by 3-5 px: a ring ~1 px thick blurred so leaves
// Canny faint, broken edges that no contour proposal reaches, but its black-hat is still one dark
// loop, which proposes the region (EllipseParams::refine_dark_loop_min_contrast), and whose
// band's middle scaled to the outer edge is a detection of its own where steps 1-6 find nothing
// (refine_dark_band_scale). Measured: 29 of 41 without either, 31 with the loops' regions, 35
// with the bands too; no false frame in any; distance error median of the small pads found
// 0.98 / 0.70 / 0.98 % (on all 1500 frames of the seed: 128 / 143 / 162 of 189). The rematch on
// the band's middle (midline_rematch_below_b_px, a later change that found one more of these
// without loops) is off, so that the loops and bands are measured alone.
TEST(PadDetectorSmall, FindsMotionBlurredSmallPadsByTheirDarkLoops) {
  eval::SweepConfig cfg;
  cfg.frames = 400;
  cfg.seed = 3;
  cfg.detector.midline_rematch_below_b_px = 0.0;
  std::string error;
  const auto world = cluttered_world(cfg, &error);
  ASSERT_TRUE(world) << error;
  struct Hits {
    int found = 0, small = 0, false_frames = 0;
    double distance_error_median = 0;
  };
  auto small_hits = [&](double min_contrast, double band_scale) {
    cfg.detector.ellipse.refine_dark_loop_min_contrast = min_contrast;
    cfg.detector.ellipse.refine_dark_band_scale = band_scale;
    const std::vector<eval::FrameResult> frames = eval::run_sweep(*world, cfg);
    Hits h;
    std::vector<double> errors;
    for (const auto& f : frames) {
      h.false_frames += f.false_positives > 0;
      if (!f.pad_visible || f.minor_px < 5 || f.minor_px >= 8 || f.view_angle_deg > 80) continue;
      ++h.small;
      if (!f.detected) continue;
      ++h.found;
      errors.push_back(std::fabs(f.errors.distance_rel));
    }
    std::sort(errors.begin(), errors.end());
    h.distance_error_median = errors.empty() ? 1.0 : errors[errors.size() / 2];
    return h;
  };
  const EllipseParams pad = PadDetectorParams{}.ellipse;
  const Hits off = small_hits(0.0, 0.0);
  const Hits loops = small_hits(pad.refine_dark_loop_min_contrast, 0.0);
  const Hits bands = small_hits(pad.refine_dark_loop_min_contrast, pad.refine_dark_band_scale);
  for (const auto& [name, h] : {std::pair{"neither", off}, {"loops", loops}, {"loops and bands", bands}})
    std::printf("%-16s small pads found %d of %d, false frames %d, distance error median %.2f %%\n", name,
                h.found, h.small, h.false_frames, 100 * h.distance_error_median);
  EXPECT_GE(loops.found, off.found + 2);
  EXPECT_GE(bands.found, loops.found + 2);
  EXPECT_LE(loops.false_frames, off.false_frames);
  EXPECT_LE(bands.false_frames, off.false_frames);
  // The bands' poses: not the biased boundaries' (1.8 % on all 1500 frames).
  EXPECT_LT(bands.distance_error_median, 0.015);
}

// Issue 2's target in the small bin, recall >= 0.9, on these 15 pads: met since the dark bands
// (refine_dark_band_scale; disabled as a known failure until then, at 11 of 15). On the eval's
// sweep it is still short: `alight eval detect --n 1500` seeds 1 / 2 / 3, 5-8 px recall 88.8 /
// 90.4 / 87.8 %. What remains there is mostly rings blurred by more than 3 px on which no
// variant of the ellipse stage finds an ellipse, even on the true region upsampled 2-3x
// (`--diagnose-small`: 7 of 48 misses at views <= 80 deg), and some 20 that the matcher rejects
// even on the true ring's ellipse. Tried before (not kept): relaxed Canny or validation in the
// pad-keyed regions, 8 or 16 of them, an image-domain check against the rendered reference
// (8 more verified on true ellipses, none on fitted ones, 0.5 ms), accepting NCC >= 0.5 below
// 8 px (+2 pads, 0.8 % false frames); oracles: Wiener deconvolution with the true motion kernel
// (15 of 31 blurred misses found), the matcher's NCC maximised from an ellipse 15 % off (26 of
// 41; kept as refine_rejected_max for matcher-rejected candidates).
TEST(PadDetectorSmall, FindsNinetyPercentOfPadsWithMinorSemiAxisFiveToEightPixels) {
  std::string missed;
  EXPECT_GE(small_pad_hits(PadDetectorParams{}, &missed), 14) << "of 15; missed:" << missed;
}

// The cascade: a pad that the ellipse detector's first pass finds and the matcher verifies is
// reported without the second pass (step 7); a frame without a verified pad runs it, and the
// small pads that only the second pass finds are still reported (the test above).
TEST(PadDetectorCascade, SecondPassRunsOnlyWithoutAVerifiedPad) {
  const CameraInfo cam = small_camera();
  PadDetector det(cam, CameraId::kFront);
  DetectContext ctx;
  ctx.attitude = EulerRpy{};
  EllipseGeometry truth;
  const cv::Mat near = render_view(cam, floor_view(1.2, 0.3, 0.0, 20.0), test::design_landpad, 5u, &truth);
  const DetectResult r = det.detect(near, ctx);
  ASSERT_FALSE(r.detections.empty());
  EXPECT_TRUE(eval::ellipse_matches(truth, r.detections.front().ellipse_px));
  EXPECT_FALSE(r.second_pass);
  EXPECT_GE(truth.b, 8.0);
  EXPECT_EQ(r.ellipse_stats.refine_regions, 0);
  const cv::Mat empty(cam.height, cam.width, CV_8UC1, cv::Scalar(128));
  const DetectResult e = det.detect(empty, ctx);
  EXPECT_TRUE(e.detections.empty());
  EXPECT_TRUE(e.second_pass);
}

// Refinement by the matcher: a small pad's ellipse off by 18 % in b, 12 % in a and 1.8 px (thin rings are
// often misfitted at b of 5-8 px) is rejected by the matcher; refined, it is verified and within the
// eval's tolerance of the true circle. The distractors' true ellipses, equally off, stay rejected.
TEST(RefineCandidateByMatch, RecoversAMisfitSmallPadAndKeepsRejectingDistractors) {
  const CameraInfo cam = small_camera();
  const Eigen::Matrix3d K = cam.K();
  const LandpadMatcher matcher;
  const Eigen::Vector3d forward = forward_in_camera(CameraId::kFront);
  auto misfit = [](const EllipseGeometry& g) {
    Ellipse e;
    e.cx = g.cx + 1.5, e.cy = g.cy - 1.0, e.a = 0.88 * g.a, e.b = 1.18 * g.b, e.theta = g.theta + 0.05;
    return e;
  };
  auto match_of = [&](const cv::Mat& img, const Ellipse& e) {
    std::vector<CirclePose> sols = conic_pose(e.conic(), K, 0.135);
    return matcher.match({img, nullptr}, K, sols, forward);
  };
  const double accept = PadDetectorParams{}.refine_accept_min_score;
  int recovered = 0, rejected_before = 0;
  for (const double yaw : {0.0, 35.0, 70.0, 105.0}) {
    const View v = floor_view(3.0, 0.75, 0.0, yaw);
    EllipseGeometry truth;
    const cv::Mat img = render_view(cam, v, test::design_landpad, unsigned(7 + yaw), &truth);
    ASSERT_LT(truth.b, 8.0);
    const Ellipse start = misfit(truth);
    if (match_of(img, start).is_landpad) continue;  // this one needs no refinement
    ++rejected_before;
    const auto rc = refine_candidate_by_match(matcher, {img, nullptr}, K, start, 0.135, 0.135, forward);
    // Recovered: verified, and above the stricter score the detector asks of refined candidates.
    if (!rc || !rc->match.is_landpad || rc->match.score < accept) continue;
    const EllipseGeometry g{rc->ellipse.cx, rc->ellipse.cy, rc->ellipse.a, rc->ellipse.b, rc->ellipse.theta};
    EXPECT_TRUE(eval::ellipse_matches(truth, g)) << yaw;
    EXPECT_LT(std::abs(g.b - truth.b), std::abs(start.b - truth.b)) << yaw;
    ++recovered;
  }
  ASSERT_GE(rejected_before, 2) << "the misfit should make the matcher reject most views";
  EXPECT_GE(recovered, rejected_before - 1);
  for (const auto& [name, design] : test::ring_distractors()) {
    for (const double yaw : {0.0, 70.0}) {
      EllipseGeometry truth;
      const cv::Mat img = render_view(cam, floor_view(3.0, 0.75, 0.0, yaw), design, 11u, &truth);
      const auto rc =
          refine_candidate_by_match(matcher, {img, nullptr}, K, misfit(truth), 0.135, 0.135, forward);
      EXPECT_FALSE(rc && rc->match.is_landpad) << name << " yaw " << yaw << " score " << (rc ? rc->match.score : -2.0);
      EXPECT_FALSE(rc && rc->match.score >= accept) << name << " yaw " << yaw;
    }
  }
}

// The eval's sweep of seed 101, first 600 frames: where a sharp grazing view makes the ring's
// band under a pixel thin across the minor axis, the first pass's edge lies 0.3-1 px outside the
// ring, which at b of 4-6 px misplaces the H in the matcher's patch (frame 344: a true ring the
// matcher verifies at 0.63 matched at 0.34 on the detected edge). Matched again on the outer
// edge its band's middle places (PadDetectorParams::midline_rematch_below_b_px), more small pads
// are verified, within the eval's tolerance, and no frame gains a false detection.
TEST(PadDetectorSmall, TheBandsMiddleRematchesThinRingsTheFirstFitMisplaced) {
  eval::SweepConfig cfg;
  cfg.frames = 600;
  cfg.seed = 101;
  std::string error;
  const auto world = cluttered_world(cfg, &error);
  ASSERT_TRUE(world) << error;
  struct Hits {
    int small_found = 0, small = 0, false_frames = 0;
  };
  auto hits = [&](double rematch_below_b_px) {
    cfg.detector.midline_rematch_below_b_px = rematch_below_b_px;
    Hits h;
    for (const auto& f : eval::run_sweep(*world, cfg)) {
      h.false_frames += f.false_positives > 0;
      if (!f.pad_visible || f.minor_px < 3 || f.minor_px >= 8 || f.view_angle_deg > 80) continue;
      ++h.small;
      h.small_found += f.detected;
    }
    return h;
  };
  const Hits off = hits(0.0);
  const Hits on = hits(PadDetectorParams{}.midline_rematch_below_b_px);
  std::printf(
      "pads with b of 3-8 px found: %d of %d without the rematch, %d with; false frames %d / %d\n",
      off.small_found, off.small, on.small_found, off.false_frames, on.false_frames);
  EXPECT_GE(on.small_found, off.small_found + 2);
  EXPECT_LE(on.false_frames, off.false_frames);
}

// The same views with the eval's distractors instead of the landpad (a plain ring, a disc,
// rings with another letter): nothing is reported.
TEST(PadDetectorSmall, RejectsDistractorsOfTheSameSize) {
  const CameraInfo cam = small_camera();
  PadDetector det(cam, CameraId::kFront);
  DetectContext ctx;
  ctx.attitude = EulerRpy{};
  for (const auto& [name, design] : test::ring_distractors()) {
    for (const double ahead : {2.6, 3.3}) {
      for (const double yaw : {0.0, 60.0, 120.0}) {
        const View v = floor_view(ahead, 0.25 * ahead, 0.0, yaw);
        const cv::Mat img = render_view(cam, v, design, unsigned(ahead * 10 + yaw), nullptr);
        const DetectResult r = det.detect(img, ctx);
        EXPECT_TRUE(r.detections.empty())
            << name << " taken for the pad: ahead " << ahead << " m, yaw " << yaw << " deg, ncc "
            << r.detections.front().match_score;
      }
    }
  }
}

}  // namespace
}  // namespace alight
