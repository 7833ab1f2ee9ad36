#include "alight/landpad/matcher.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <ctime>
#include <opencv2/imgproc.hpp>
#include <random>

#include "../pose/pose_test_util.h"
#include "alight/core/pad_yaw.h"
#include "alight/pose/conic.h"
#include "alight/pose/disambiguation.h"
#include "render_test_util.h"

namespace alight {
namespace {

constexpr double kR = 0.135;

double yaw_error_deg(double a, double b) { return std::abs(wrap_yaw_mod180_deg(a - b)); }

/// The minor semi-axis of the pad's outline in a view (rectified pixels).
double minor_px(const test::PadView& v) {
  return ellipse_from_conic(project_circle(test::rect_K(v.camera), v.R_cam_pad, v.p_pad_in_cam, kR))
      ->b;
}

/// The tests' render options: sensor noise of 3 grey levels, drawn from `seed`.
test::RenderOptions noisy(unsigned seed) {
  test::RenderOptions ro;
  ro.noise_sigma = 3.0;
  ro.seed = seed;
  return ro;
}

struct ViewResult {
  LandpadMatch match;
  double true_yaw_deg = 0.0;
  int true_solution = -1;
  double minor_px = 0.0;
};

ViewResult match_view(const LandpadMatcher& matcher, const test::PadView& v,
                      const test::PadDesign& design, const test::RenderOptions& ro = {}) {
  ViewResult out;
  const Eigen::Matrix3d K = test::rect_K(v.camera);
  const cv::Mat img = test::render_pad(K, v.R_cam_pad, v.p_pad_in_cam, kR, design, ro);
  const Eigen::Matrix3d C = project_circle(K, v.R_cam_pad, v.p_pad_in_cam, kR);
  out.minor_px = ellipse_from_conic(C)->b;
  const auto sols = conic_pose(C, K, kR);
  for (size_t i = 0; i < sols.size(); ++i)
    if ((sols[i].n_in_cam - v.R_cam_pad.col(2)).norm() < 1e-6) out.true_solution = int(i);
  const Eigen::Vector3d f = forward_in_camera(v.camera);
  out.match = matcher.match({img, nullptr}, K, sols, f);
  out.true_yaw_deg = pad_yaw_deg(v.R_cam_pad, f);
  return out;
}

TEST(Matcher, ParamsValidate) {
  EXPECT_TRUE(LandpadMatchParams{}.validate().empty());
  LandpadMatchParams p;
  p.inner_radius_r = 0.9;
  EXPECT_FALSE(p.validate().empty());
  p = {};
  p.patch_size_px = 4;
  EXPECT_FALSE(p.validate().empty());
  p = {};
  p.refine_min_grey_ncc = 1.5;
  EXPECT_FALSE(p.validate().empty());
}

TEST(Matcher, FineRefinementGateKeepsPadsAndRejectsDistractors) {
  // The fine angle steps are skipped below refine_min_grey_ncc: a pad's solutions must give
  // the same result as with the refinement always on, and distractors must stay rejected.
  LandpadMatchParams always;
  always.refine_min_grey_ncc = -1.0;
  const LandpadMatcher gated, full(always);
  std::mt19937 rng(505);
  int pads = 0, skipped_solutions = 0;
  while (pads < 40) {
    const auto v = test::random_forward_view(rng, kR, 80.0, 0.15);
    if (minor_px(v) < 8.0) continue;
    ++pads;
    const test::RenderOptions ro = noisy(static_cast<unsigned>(pads));
    const auto g = match_view(gated, v, test::design_landpad, ro);
    const auto f = match_view(full, v, test::design_landpad, ro);
    EXPECT_EQ(g.match.is_landpad, f.match.is_landpad);
    EXPECT_EQ(g.match.best_solution, f.match.best_solution);
    EXPECT_NEAR(g.match.score, f.match.score, 1e-12);
    EXPECT_NEAR(yaw_error_deg(g.match.yaw_deg, f.match.yaw_deg), 0.0, 1e-9);
    for (size_t i = 0; i < g.match.per_solution.size(); ++i)
      skipped_solutions += g.match.per_solution[i].score != f.match.per_solution[i].score;
    const std::vector<test::PadDesign> distractors{test::design_ring, test::design_x,
                                                   test::design_o};
    for (const auto& d : distractors) {
      EXPECT_FALSE(match_view(gated, v, d, ro).match.is_landpad);
      EXPECT_FALSE(match_view(full, v, d, ro).match.is_landpad);
    }
  }
  std::printf("gate: %d pad solutions of %d scored differently\n", skipped_solutions, 2 * pads);
}

TEST(Matcher, ReferenceIsTheUprightH) {
  const LandpadMatcher m;
  const cv::Mat& ref = m.reference();
  ASSERT_EQ(ref.rows, 64);
  auto at = [&](double x, double y) {  // pad coordinates (units of r) -> reference value
    const int j = static_cast<int>((x + 1.0) * 32.0), i = static_cast<int>((1.0 - y) * 32.0);
    return ref.at<float>(i, j);
  };
  EXPECT_EQ(at(0.25, 0.4), 1.0f);    // right bar, upper half
  EXPECT_EQ(at(-0.25, -0.4), 1.0f);  // left bar, lower half
  EXPECT_EQ(at(0.0, 0.0), 1.0f);     // crossbar
  EXPECT_EQ(at(0.0, 0.4), 0.0f);     // between the bars
  EXPECT_EQ(at(0.4, 0.65), 0.0f);
  EXPECT_EQ(at(0.0, 0.92), 1.0f);  // ring
}

TEST(Matcher, ForwardCameraViewsScoreHighWithAccurateYaw) {
  // Pad 0.15-1.5 m below the camera (the paper's pad lies on a 0.14 m box), viewing angles up to
  // 80 deg, minor semi-axis >= 15 px (the yaw requirement of issue 2).
  const LandpadMatcher matcher;
  std::mt19937 rng(101);
  std::vector<double> yaw_err, score;
  int right_solution = 0, n = 0, oblique = 0;
  while (n < 150) {
    const auto v = test::random_forward_view(rng, kR, 80.0, 0.15);
    if (minor_px(v) < 15.0) continue;
    ++n;
    if (v.viewing_angle_deg > 70.0) ++oblique;
    test::RenderOptions ro;
    ro.noise_sigma = 4.0;
    ro.seed = static_cast<unsigned>(n);
    const auto r = match_view(matcher, v, test::design_landpad, ro);
    EXPECT_TRUE(r.match.is_landpad) << "score " << r.match.score << " view " << v.viewing_angle_deg;
    const double e = yaw_error_deg(r.match.yaw_deg, r.true_yaw_deg);
    EXPECT_LT(e, 3.0) << "view " << v.viewing_angle_deg << " minor " << r.minor_px;
    yaw_err.push_back(e);
    score.push_back(r.match.score);
    right_solution += r.match.best_solution == r.true_solution ? 1 : 0;
  }
  std::sort(yaw_err.begin(), yaw_err.end());
  std::sort(score.begin(), score.end());
  std::printf(
      "forward: %d views (%d beyond 70 deg), score min %.3f median %.3f, yaw error median "
      "%.2f max %.2f deg, true pose solution matched best in %d\n",
      n, oblique, score.front(), score[score.size() / 2], yaw_err[yaw_err.size() / 2],
      yaw_err.back(), right_solution);
  EXPECT_GT(oblique, 10);
}

TEST(Matcher, BottomCameraViews) {
  const LandpadMatcher matcher;
  std::mt19937 rng(202);
  std::vector<double> yaw_err;
  int n = 0;
  double min_score = 1.0;
  while (n < 80) {
    const auto v = test::random_bottom_view(rng, kR);
    if (minor_px(v) < 15.0) continue;
    ++n;
    const auto r = match_view(matcher, v, test::design_landpad);
    EXPECT_TRUE(r.match.is_landpad) << r.match.score;
    const double e = yaw_error_deg(r.match.yaw_deg, r.true_yaw_deg);
    EXPECT_LT(e, 3.0);
    yaw_err.push_back(e);
    min_score = std::min(min_score, r.match.score);
  }
  std::sort(yaw_err.begin(), yaw_err.end());
  std::printf("bottom: %d views, score min %.3f, yaw error median %.2f max %.2f deg\n", n,
              min_score, yaw_err[yaw_err.size() / 2], yaw_err.back());
}

TEST(Matcher, RobustToEllipseErrors) {
  // The detector's ellipse is off by ~0.3 px (centre, axes) and a matching angle: the poses
  // from it still verify the pad with an accurate yaw.
  const LandpadMatcher matcher;
  std::mt19937 rng(808);
  std::normal_distribution<double> N(0.0, 0.3);
  const Eigen::Matrix3d K = test::rect_K(CameraId::kFront);
  const Eigen::Vector3d f = forward_in_camera(CameraId::kFront);
  std::vector<double> yaw_err;
  int n = 0, ok = 0;
  while (n < 60) {
    const auto v = test::random_forward_view(rng, kR, 80.0, 0.15);
    auto e = *ellipse_from_conic(project_circle(K, v.R_cam_pad, v.p_pad_in_cam, kR));
    if (e.b < 15.0) continue;
    ++n;
    const cv::Mat img = test::render_pad(K, v.R_cam_pad, v.p_pad_in_cam, kR, test::design_landpad);
    e.cx += N(rng);
    e.cy += N(rng);
    e.a += N(rng);
    e.b += N(rng);
    e.theta += N(rng) / e.a;
    const auto sols = conic_pose(conic_from_ellipse(e), K, kR);
    const auto m = matcher.match({img, nullptr}, K, sols, f);
    ok += m.is_landpad ? 1 : 0;
    yaw_err.push_back(yaw_error_deg(m.yaw_deg, pad_yaw_deg(v.R_cam_pad, f)));
  }
  std::sort(yaw_err.begin(), yaw_err.end());
  std::printf("ellipse noise 0.3 px: %d / %d verified, yaw error median %.2f p95 %.2f deg\n", ok, n,
              yaw_err[yaw_err.size() / 2], yaw_err[yaw_err.size() * 95 / 100]);
  EXPECT_EQ(ok, n);
  // Measured: median ~1.4 deg, p95 ~3.9 deg. The yaw inherits the normal's error (the yaw is
  // measured in the plane of the estimated normal), so the 3 deg goal needs ellipses better than
  // 0.3 px at these (mostly very oblique) views.
  EXPECT_LT(yaw_err[yaw_err.size() / 2], 2.0);
  EXPECT_LT(yaw_err[yaw_err.size() * 95 / 100], 5.0);
}

TEST(Matcher, SmallPadsStillMatch) {
  // Minor semi-axis 6-15 px: verified (score above threshold) in most views; yaw is rougher.
  const LandpadMatcher matcher;
  std::mt19937 rng(303);
  int n = 0, ok = 0;
  std::vector<double> yaw_err;
  while (n < 100) {
    const auto v = test::random_forward_view(rng, kR, 80.0, 0.15);
    const double b = minor_px(v);
    if (b < 6.0 || b >= 15.0) continue;
    ++n;
    const auto r = match_view(matcher, v, test::design_landpad);
    ok += r.match.is_landpad ? 1 : 0;
    yaw_err.push_back(yaw_error_deg(r.match.yaw_deg, r.true_yaw_deg));
  }
  std::sort(yaw_err.begin(), yaw_err.end());
  std::printf("small (6 <= b < 15 px): %d / %d verified, yaw error median %.2f p90 %.2f deg\n", ok,
              n, yaw_err[yaw_err.size() / 2], yaw_err[yaw_err.size() * 9 / 10]);
  EXPECT_GE(ok, 85);
}

// A shadow's hard edge through the pad's centre (the light falls to `factor` on one side) and a
// falloff to 0.6 across the frame: what a drone's own shadow or a window does to a printed pad.
cv::Mat shade(const cv::Mat& img, double cx, double cy, double angle_rad, double factor) {
  cv::Mat out(img.size(), CV_8UC1);
  const double nx = std::sin(angle_rad), ny = -std::cos(angle_rad);
  for (int v = 0; v < img.rows; ++v)
    for (int u = 0; u < img.cols; ++u) {
      const double side = (u - cx) * nx + (v - cy) * ny > 0 ? factor : 1.0;
      const double falloff = 1.0 - 0.4 * u / (img.cols - 1.0);
      out.at<std::uint8_t>(v, u) =
          cv::saturate_cast<std::uint8_t>(img.at<std::uint8_t>(v, u) * side * falloff);
    }
  return out;
}

TEST(Matcher, ShadowAcrossThePadIsFlattenedAway) {
  // Minor semi-axis >= 10 px, a shadow at 45 % of the light across the centre at any angle.
  LandpadMatchParams raw_params;
  raw_params.flatten_half_r = 0.0;  // the paper's Otsu on the patch as it is
  const LandpadMatcher flattening, raw(raw_params);
  std::mt19937 rng(404);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * kPi);
  int n = 0, ok_flat = 0, ok_raw = 0;
  std::vector<double> yaw_err;
  while (n < 60) {
    const auto v = test::random_forward_view(rng, kR, 75.0, 0.15);
    const Eigen::Matrix3d K = test::rect_K(v.camera);
    const Eigen::Matrix3d C = project_circle(K, v.R_cam_pad, v.p_pad_in_cam, kR);
    const auto e = ellipse_from_conic(C);
    if (e->b < 10.0) continue;
    ++n;
    const test::RenderOptions ro = noisy(static_cast<unsigned>(n));
    const cv::Mat img =
        shade(test::render_pad(K, v.R_cam_pad, v.p_pad_in_cam, kR, test::design_landpad, ro), e->cx,
              e->cy, angle(rng), 0.45);
    const auto sols = conic_pose(C, K, kR);
    const Eigen::Vector3d f = forward_in_camera(v.camera);
    const LandpadMatch m = flattening.match({img, nullptr}, K, sols, f);
    ok_flat += m.is_landpad ? 1 : 0;
    ok_raw += raw.match({img, nullptr}, K, sols, f).is_landpad ? 1 : 0;
    if (m.is_landpad) yaw_err.push_back(yaw_error_deg(m.yaw_deg, pad_yaw_deg(v.R_cam_pad, f)));
  }
  std::sort(yaw_err.begin(), yaw_err.end());
  std::printf(
      "shadowed (b >= 10 px): %d / %d verified flattened, %d / %d as they are; yaw error median "
      "%.2f deg\n",
      ok_flat, n, ok_raw, n, yaw_err.empty() ? -1.0 : yaw_err[yaw_err.size() / 2]);
  EXPECT_GE(ok_flat, 57);           // 95 %
  EXPECT_LE(ok_raw, ok_flat - 10);  // the flattening is what does it
  ASSERT_FALSE(yaw_err.empty());
  EXPECT_LT(yaw_err[yaw_err.size() / 2], 1.0);
}

/// Motion blur (a line of length_px at angle_deg, as eval detect's degradation) then Gaussian
/// noise of sigma grey levels.
cv::Mat motion_blurred(const cv::Mat& img, double length_px, double angle_deg, double sigma,
                       unsigned seed) {
  const int k = 2 * static_cast<int>(std::ceil(0.5 * length_px)) + 3;
  cv::Mat kernel = cv::Mat::zeros(k, k, CV_32FC1);
  const double c = 0.5 * (k - 1), ca = std::cos(deg2rad(angle_deg)),
               sa = std::sin(deg2rad(angle_deg));
  for (int s = 0; s <= 40; ++s) {  // the line, densely sampled, bilinear splats
    const double t = (s / 40.0 - 0.5) * length_px;
    const double x = c + t * ca, y = c + t * sa;
    const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
    const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
    kernel.at<float>(y0, x0) += (1 - fx) * (1 - fy);
    kernel.at<float>(y0, x0 + 1) += fx * (1 - fy);
    kernel.at<float>(y0 + 1, x0) += (1 - fx) * fy;
    kernel.at<float>(y0 + 1, x0 + 1) += fx * fy;
  }
  kernel /= cv::sum(kernel)[0];
  cv::Mat f, noise(img.size(), CV_32FC1);
  img.convertTo(f, CV_32FC1);
  cv::filter2D(f, f, -1, kernel, {-1, -1}, 0, cv::BORDER_REPLICATE);
  cv::theRNG().state = seed;
  cv::randn(noise, 0.0, sigma);
  cv::Mat out;
  cv::Mat(f + noise).convertTo(out, CV_8UC1);
  return out;
}

TEST(Matcher, BlurredSmallPadsAreVerifiedAgainstTheBlurredDesignAndBlurredLettersAreNot) {
  // Pads of b 5-8 px under motion blur of 3.5-5.5 px: the binary NCC of the paper's step 5 rejects
  // most; the blur-matched check (LandpadMatchParams::blur_*) verifies them from their true
  // ellipse, and still rejects every ring distractor seen the same way.
  LandpadMatchParams off_params;
  off_params.blur_check_below_b_px = 0.0;
  const LandpadMatcher with_check, without_check(off_params);
  std::mt19937 rng(505);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<std::pair<test::PadView, std::array<double, 2>>> views;  // view, blur length, angle
  while (views.size() < 40) {
    const auto v = test::random_forward_view(rng, kR, 78.0, 0.15);
    const double b = minor_px(v);
    if (b < 5.0 || b >= 8.0) continue;
    views.push_back({v, {3.5 + 2.0 * U(rng), 180.0 * U(rng)}});
  }
  auto run = [&](const LandpadMatcher& matcher, const test::PadDesign& design) {
    int accepted = 0;
    for (size_t i = 0; i < views.size(); ++i) {
      const auto& [v, blur] = views[i];
      const Eigen::Matrix3d K = test::rect_K(v.camera);
      test::RenderOptions ro;
      ro.supersampling = 2;
      const cv::Mat img =
          motion_blurred(test::render_pad(K, v.R_cam_pad, v.p_pad_in_cam, kR, design, ro), blur[0],
                         blur[1], 4.0, static_cast<unsigned>(i + 1));
      const Eigen::Matrix3d C = project_circle(K, v.R_cam_pad, v.p_pad_in_cam, kR);
      const auto sols = conic_pose(C, K, kR);
      accepted += matcher.match({img, nullptr}, K, sols, forward_in_camera(v.camera)).is_landpad;
    }
    return accepted;
  };
  const int ok_with = run(with_check, test::design_landpad);
  const int ok_without = run(without_check, test::design_landpad);
  std::printf("blurred pads, b 5-8 px: %d / %zu verified with the check, %d / %zu without\n",
              ok_with, views.size(), ok_without, views.size());
  EXPECT_GE(ok_with, 34);  // 85 %
  EXPECT_GE(ok_with, ok_without + 4);
  for (const auto& d : test::ring_distractors()) {
    const int accepted = run(with_check, d.design);
    std::printf("blurred distractor %-12s accepted %d\n", d.name, accepted);
    EXPECT_EQ(accepted, 0) << d.name;
  }
}

TEST(Matcher, RejectsDistractors) {
  const LandpadMatcher matcher;
  std::vector<test::NamedDesign> designs = test::ring_distractors();
  designs.push_back({"texture in ring", test::design_random_texture(5, true)});
  designs.push_back({"texture", test::design_random_texture(6, false)});
  designs.push_back({"texture 2", test::design_random_texture(7, true)});
  std::mt19937 rng(404);
  std::vector<test::PadView> views;
  while (views.size() < 40) {
    const bool bottom = views.size() % 4 == 3;
    const auto v =
        bottom ? test::random_bottom_view(rng, kR) : test::random_forward_view(rng, kR, 80.0, 0.15);
    if (minor_px(v) >= 8.0) views.push_back(v);
  }
  for (const auto& d : designs) {
    double worst = -1.0;
    int accepted = 0;
    for (size_t i = 0; i < views.size(); ++i) {
      const test::RenderOptions ro = noisy(static_cast<unsigned>(i));
      const auto r = match_view(matcher, views[i], d.design, ro);
      worst = std::max(worst, r.match.score);
      accepted += r.match.is_landpad ? 1 : 0;
    }
    std::printf("distractor %-16s max score %.3f\n", d.name, worst);
    EXPECT_EQ(accepted, 0) << d.name;
  }
}

TEST(Matcher, LargeCandidatesMustCorrelateBetter) {
  // GIVEN close views (b >= 40 px, as the bottom camera sees a marker from 1 m) of a ring with
  // an "E" (the scene's glyph: a bar and three arms), which Otsu's binary NCC scores above the
  // paper's 0.6 in some of them, and of the pad
  const LandpadMatcher matcher;
  EXPECT_DOUBLE_EQ(matcher.params().min_score_at(10.0), matcher.params().min_score);
  EXPECT_DOUBLE_EQ(matcher.params().min_score_at(100.0), matcher.params().large_min_score);
  std::mt19937 rng(606);
  int views = 0, e_above_paper = 0, e_accepted = 0, pad_accepted = 0;
  double e_best = -1.0, pad_worst = 2.0;
  while (views < 30) {
    const auto v = test::random_bottom_view(rng, kR);
    if (minor_px(v) < 40.0) continue;
    ++views;
    const test::RenderOptions ro = noisy(static_cast<unsigned>(views));
    const auto e = match_view(matcher, v, test::design_e, ro);
    e_above_paper += e.match.score >= matcher.params().min_score;
    e_accepted += e.match.is_landpad;
    e_best = std::max(e_best, e.match.score);
    const auto pad = match_view(matcher, v, test::design_landpad, ro);
    pad_accepted += pad.match.is_landpad;
    pad_worst = std::min(pad_worst, pad.match.score);
  }
  std::printf("close views: E best %.3f (%d of %d above 0.6), pad worst %.3f\n", e_best,
              e_above_paper, views, pad_worst);
  // THEN the E passes the paper's threshold but not the large candidates' one; the pad passes it
  EXPECT_GE(e_above_paper, 1);
  EXPECT_EQ(e_accepted, 0);
  EXPECT_EQ(pad_accepted, views);
}

TEST(Matcher, EvaluatesInTheGivenOrderAndGivesUpAfterAHopelessSolution) {
  // GIVEN forward views (b >= 10 px) of the pad and of a textured disc without an H
  const LandpadMatcher matcher;
  std::mt19937 rng(505);
  int views = 0, skipped = 0;
  while (views < 20) {
    const auto v = test::random_forward_view(rng, kR, 80.0, 0.15);
    const Eigen::Matrix3d K = test::rect_K(v.camera);
    const Eigen::Matrix3d C = project_circle(K, v.R_cam_pad, v.p_pad_in_cam, kR);
    if (ellipse_from_conic(C)->b < 10.0) continue;
    const auto sols = conic_pose(C, K, kR);
    if (sols.size() != 2) continue;
    ++views;
    int truth = 0;
    for (int i = 0; i < 2; ++i)
      if ((sols[i].n_in_cam - v.R_cam_pad.col(2)).norm() < 1e-6) truth = i;
    const Eigen::Vector3d f = forward_in_camera(v.camera);
    const test::RenderOptions ro = noisy(static_cast<unsigned>(views));
    const cv::Mat pad =
        test::render_pad(K, v.R_cam_pad, v.p_pad_in_cam, kR, test::design_landpad, ro);
    const cv::Mat tex = test::render_pad(K, v.R_cam_pad, v.p_pad_in_cam, kR,
                                         test::design_random_texture(9, false), ro);
    // WHEN the true solution goes first and the matcher may give up below 0.3
    const std::array<int, 2> true_first{truth, 1 - truth};
    const LandpadMatch both = matcher.match({pad, nullptr}, K, sols, f);
    const LandpadMatch ordered = matcher.match({pad, nullptr}, K, sols, f, true_first, 0.3);
    // THEN the pad is verified exactly as with both solutions matched in their own order
    ASSERT_TRUE(both.is_landpad);
    EXPECT_TRUE(ordered.is_landpad);
    EXPECT_EQ(ordered.best_solution, both.best_solution);
    EXPECT_DOUBLE_EQ(ordered.score, both.score);
    EXPECT_DOUBLE_EQ(ordered.yaw_deg, both.yaw_deg);
    // AND on the texture the second solution is matched only if the first scored 0.3 or more,
    // per_solution staying in the solutions' order
    const LandpadMatch t = matcher.match({tex, nullptr}, K, sols, f, true_first, 0.3);
    ASSERT_EQ(t.per_solution.size(), 2u);
    EXPECT_TRUE(t.per_solution[truth].evaluated);
    EXPECT_FALSE(t.is_landpad);
    const bool gave_up = t.per_solution[truth].score < 0.3;
    EXPECT_EQ(t.per_solution[1 - truth].evaluated, !gave_up);
    skipped += gave_up ? 1 : 0;
  }
  std::printf("textured disc: the other solution skipped on %d of %d views\n", skipped, views);
  EXPECT_GE(skipped, 10);
}

TEST(Matcher, SmallVeryObliquePadWithBlur) {
  // Minor semi-axis ~9 px at ~75 deg (the H's bars ~2 px across), blurred (defocus and pixel
  // footprint, sigma 0.8 px) and noisy: accepted with an accurate yaw; distractors of the same
  // size in the same views rejected.
  const LandpadMatcher matcher;
  std::mt19937 rng(909);
  const Eigen::Matrix3d K = test::rect_K(CameraId::kFront);
  const Eigen::Vector3d f = forward_in_camera(CameraId::kFront);
  std::vector<test::PadView> views;
  while (views.size() < 16) {
    const auto v = test::random_forward_view(rng, kR, 80.0, 0.15);
    if (v.viewing_angle_deg < 72.0 || v.viewing_angle_deg > 78.0) continue;
    const double b = ellipse_from_conic(project_circle(K, v.R_cam_pad, v.p_pad_in_cam, kR))->b;
    if (b >= 8.0 && b <= 10.5) views.push_back(v);
  }
  auto run = [&](const test::PadView& v, const test::PadDesign& d, unsigned seed) {
    test::RenderOptions ro;
    cv::Mat img = test::render_pad(K, v.R_cam_pad, v.p_pad_in_cam, kR, d, ro);
    cv::GaussianBlur(img, img, cv::Size(0, 0), 0.8);
    cv::Mat noise(img.size(), CV_16SC1);
    cv::RNG(seed).fill(noise, cv::RNG::NORMAL, 0.0, 3.0);
    cv::Mat sum;
    cv::add(img, noise, sum, cv::noArray(), CV_16SC1);
    sum.convertTo(img, CV_8UC1);
    const auto sols = conic_pose(project_circle(K, v.R_cam_pad, v.p_pad_in_cam, kR), K, kR);
    return matcher.match({img, nullptr}, K, sols, f);
  };
  int ok = 0;
  std::vector<double> yaw_err;
  double min_score = 1.0;
  for (size_t i = 0; i < views.size(); ++i) {
    const auto m = run(views[i], test::design_landpad, static_cast<unsigned>(i));
    ok += m.is_landpad ? 1 : 0;
    min_score = std::min(min_score, m.score);
    const double e = yaw_error_deg(m.yaw_deg, pad_yaw_deg(views[i].R_cam_pad, f));
    yaw_err.push_back(e);
    EXPECT_LT(e, 5.0) << "view " << views[i].viewing_angle_deg;
  }
  std::sort(yaw_err.begin(), yaw_err.end());
  std::printf(
      "b 8-10.5 px, view 72-78 deg, blur 0.8 px: %d / %zu verified, score min %.3f, yaw "
      "error median %.2f max %.2f deg\n",
      ok, views.size(), min_score, yaw_err[yaw_err.size() / 2], yaw_err.back());
  EXPECT_GE(ok, static_cast<int>(views.size()) - 1);
  std::vector<test::NamedDesign> distractors = test::ring_distractors();
  distractors.push_back({"texture in ring", test::design_random_texture(5, true)});
  for (const auto& [name, design] : distractors) {
    double worst = -1.0;
    for (size_t i = 0; i < views.size(); ++i) {
      const auto m = run(views[i], design, static_cast<unsigned>(100 + i));
      worst = std::max(worst, m.score);
      EXPECT_FALSE(m.is_landpad) << name << " score " << m.score;
    }
    std::printf("  small oblique distractor %-16s max score %.3f\n", name, worst);
  }
}

TEST(Matcher, RawDistortedImageThroughTheRectifier) {
  auto cam = load_camera_info(default_calibration_path(CameraId::kFront));
  ASSERT_TRUE(cam.ok());
  const Rectifier rectifier(*cam);
  const Eigen::Matrix3d K = rectifier.rectified_camera().K();
  const LandpadMatcher matcher;
  std::mt19937 rng(505);
  int n = 0;
  while (n < 12) {
    const auto v = test::random_forward_view(rng, kR, 78.0, 0.15);
    const Eigen::Matrix3d C = project_circle(K, v.R_cam_pad, v.p_pad_in_cam, kR);
    if (ellipse_from_conic(C)->b < 15.0) continue;
    ++n;
    test::RenderOptions ro;
    ro.distorted = &*cam;
    const cv::Mat raw =
        test::render_pad(K, v.R_cam_pad, v.p_pad_in_cam, kR, test::design_landpad, ro);
    const auto sols = conic_pose(C, K, kR);
    const Eigen::Vector3d f = forward_in_camera(CameraId::kFront);
    const auto m = matcher.match({raw, &rectifier}, K, sols, f);
    EXPECT_TRUE(m.is_landpad) << m.score;
    EXPECT_LT(yaw_error_deg(m.yaw_deg, pad_yaw_deg(v.R_cam_pad, f)), 3.0);
    // Sampling the raw image as if it were rectified is wrong near the borders (strong barrel
    // distortion): the rectifier path is what makes the raw image usable.
  }
}

TEST(Matcher, DegenerateInputs) {
  const LandpadMatcher matcher;
  const Eigen::Matrix3d K = test::rect_K(CameraId::kFront);
  const Eigen::Vector3d f = forward_in_camera(CameraId::kFront);
  cv::Mat blank(360, 640, CV_8UC1, cv::Scalar(128));
  std::mt19937 rng(606);
  const auto v = test::random_forward_view(rng, kR);
  const auto sols = conic_pose(project_circle(K, v.R_cam_pad, v.p_pad_in_cam, kR), K, kR);
  const auto m = matcher.match({blank, nullptr}, K, sols, f);
  EXPECT_FALSE(m.is_landpad);
  EXPECT_LE(m.score, 0.0);
  EXPECT_FALSE(matcher.match({cv::Mat(), nullptr}, K, sols, f).is_landpad);
  EXPECT_FALSE(matcher.match({blank, nullptr}, K, {}, f).is_landpad);
  cv::Mat color(360, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  EXPECT_FALSE(matcher.match({color, nullptr}, K, sols, f).is_landpad);
  // A pose far off the image: not evaluated.
  CirclePose off;
  off.p_center_in_cam = {50.0, 0.0, 1.0};
  off.n_in_cam = {0, -1, 0};
  off.radius_m = kR;
  const auto mo = matcher.match({blank, nullptr}, K, {off}, f);
  ASSERT_EQ(mo.per_solution.size(), 1u);
  EXPECT_FALSE(mo.per_solution[0].evaluated);
  EXPECT_EQ(mo.best_solution, -1);
}

double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

TEST(Matcher, Timing) {
  // Informative only (not asserted): time per candidate (two pose solutions) over typical
  // forward-camera candidates, minor semi-axis 8-40 px.
  auto cam = load_camera_info(default_calibration_path(CameraId::kFront));
  ASSERT_TRUE(cam.ok());
  const Rectifier rectifier(*cam);
  const Eigen::Matrix3d K = test::rect_K(CameraId::kFront);
  std::mt19937 rng(707);
  struct Case {
    cv::Mat img;
    std::vector<CirclePose> sols;
  };
  std::vector<Case> cases;
  while (cases.size() < 20) {
    const auto v = test::random_forward_view(rng, kR, 80.0, 0.15);
    const Eigen::Matrix3d C = project_circle(K, v.R_cam_pad, v.p_pad_in_cam, kR);
    const double b = ellipse_from_conic(C)->b;
    if (b < 8.0 || b > 40.0) continue;
    cases.push_back({test::render_pad(K, v.R_cam_pad, v.p_pad_in_cam, kR, test::design_landpad),
                     conic_pose(C, K, kR)});
  }
  for (const int patch : {64, 48}) {
    LandpadMatchParams p;
    p.patch_size_px = patch;
    const LandpadMatcher matcher(p);
    for (const Rectifier* rect : {static_cast<const Rectifier*>(nullptr), &rectifier}) {
      const int reps = 20;
      double sink = 0.0;
      // Thread CPU time: the machine is shared, wall time would count other processes.
      const double t0 = thread_cpu_us();
      for (int i = 0; i < reps; ++i)
        for (const auto& c : cases)
          sink += matcher.match({c.img, rect}, K, c.sols, Eigen::Vector3d::UnitZ()).score;
      const double t1 = thread_cpu_us();
      const double count = static_cast<double>(reps) * static_cast<double>(cases.size());
      // (The raw path samples the same images as if raw: timing only, scores are meaningless.)
      std::printf("match, patch %d, %s: %.1f us CPU per candidate (mean score %.2f)\n", patch,
                  rect ? "raw image + rectifier" : "rectified image", (t1 - t0) / count,
                  sink / count);
    }
  }
}

}  // namespace
}  // namespace alight
