#include "alight/ellipse/detector.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <opencv2/imgproc.hpp>

#include "arc_link.h"
#include "testing/synthetic.h"

namespace alight {
namespace {

using testing::fill_ellipse;
using testing::make_ellipse;
using testing::scaled;

double angle_diff(double a, double b) {
  double d = std::fmod(std::fabs(a - b), M_PI);
  return std::min(d, M_PI - d);
}

const Ellipse* find_match(const std::vector<Ellipse>& found, const Ellipse& g) {
  const Ellipse* best = nullptr;
  for (const Ellipse& d : found)
    if (testing::same_ellipse(d, g) && (!best || std::hypot(d.cx - g.cx, d.cy - g.cy) <
                                                     std::hypot(best->cx - g.cx, best->cy - g.cy)))
      best = &d;
  return best;
}

void add_noise(cv::Mat& img, double sigma, unsigned seed) {
  cv::RNG rng(seed);
  cv::Mat n(img.size(), CV_16S), f;
  rng.fill(n, cv::RNG::NORMAL, 0, sigma);
  img.convertTo(f, CV_16S);
  f += n;
  f.convertTo(img, CV_8U);
}

std::vector<Ellipse> known_ellipses() {
  return {make_ellipse(100.3, 90.7, 50, 30, 0.4),   make_ellipse(260.5, 80.2, 25, 25, 0),
          make_ellipse(420.8, 100.1, 70, 20, -0.9), make_ellipse(560.2, 90.6, 12, 8, 1.2),
          make_ellipse(150.6, 260.4, 60, 45, -0.2), make_ellipse(330.1, 270.9, 8, 6, 0.7)};
}

TEST(EllipseDetector, FindsDrawnEllipsesWithSubpixelCentres) {
  cv::Mat img(360, 640, CV_8UC1, cv::Scalar(90));
  const auto truth = known_ellipses();
  for (size_t i = 0; i < truth.size(); ++i) fill_ellipse(img, truth[i], i % 2 ? 220 : 20);
  // A pad-like ring.
  const Ellipse ring = make_ellipse(500.4, 260.3, 55, 30, 0.25);
  fill_ellipse(img, ring, 15);
  fill_ellipse(img, scaled(ring, 0.84), 90);
  add_noise(img, 3.0, 7);

  EllipseStats st;
  EllipseDetector det;
  const auto found = det.detect(img, &st);
  auto all = truth;
  all.push_back(ring);
  all.push_back(scaled(ring, 0.84));
  for (const Ellipse& g : all) {
    const Ellipse* d = find_match(found, g);
    ASSERT_NE(d, nullptr) << "missed ellipse at " << g.cx << "," << g.cy;
    EXPECT_LT(std::hypot(d->cx - g.cx, d->cy - g.cy), 0.5) << g.cx << "," << g.cy;
    EXPECT_NEAR(d->a, g.a, std::max(1.0, 0.03 * g.a));
    EXPECT_NEAR(d->b, g.b, std::max(1.0, 0.03 * g.b));
    if (g.a > 1.2 * g.b) {
      EXPECT_LT(angle_diff(d->theta, g.theta), 0.05);
    }
    EXPECT_LT(d->residual, 0.075);
    EXPECT_GT(d->coverage, 0.8);
  }
  EXPECT_EQ(found.size(), all.size());  // nothing else
  EXPECT_GT(st.contours, 0);
  EXPECT_GT(st.total_ms, 0);
}

TEST(EllipseDetector, FindsDarkLowContrastEllipse) {
  cv::Mat img(240, 320, CV_8UC1, cv::Scalar(12));
  const Ellipse g = make_ellipse(160.5, 120.5, 40, 25, 0.3);
  fill_ellipse(img, g, 24);
  add_noise(img, 1.5, 3);
  const auto found = detect_ellipses(img);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_LT(std::hypot(found[0].cx - g.cx, found[0].cy - g.cy), 0.5);
}

TEST(EllipseDetector, FindsEllipseCrossedByALine) {
  cv::Mat img(240, 320, CV_8UC1, cv::Scalar(200));
  const Ellipse g = make_ellipse(160.2, 120.7, 60, 35, -0.4);
  fill_ellipse(img, g, 40);
  cv::line(img, {0, 60}, {319, 200}, cv::Scalar(120), 3, cv::LINE_AA);
  cv::line(img, {100, 0}, {200, 239}, cv::Scalar(250), 2, cv::LINE_AA);
  add_noise(img, 2.0, 5);
  const auto found = detect_ellipses(img);
  const Ellipse* d = find_match(found, g);
  ASSERT_NE(d, nullptr);
  EXPECT_LT(std::hypot(d->cx - g.cx, d->cy - g.cy), 0.7);
  EXPECT_EQ(found.size(), 1u);
}

// A cloud-like texture (blurred noise, stretched): blobs whose outlines wiggle at the scale of a
// few pixels, like foliage, fruit or fabric in a photograph.
cv::Mat cloud_texture(cv::Size size, double blur_sigma, unsigned seed) {
  cv::Mat n(size, CV_32F), img;
  cv::RNG(seed).fill(n, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::GaussianBlur(n, n, cv::Size(0, 0), blur_sigma);
  cv::normalize(n, n, 0, 255, cv::NORM_MINMAX);
  n.convertTo(img, CV_8U);
  return img;
}

TEST(EllipseDetector, PhotographChecksRejectTextureAndKeepTheEllipses) {
  const EllipseParams paper = paper_validation(EllipseParams{});
  // 24 textures: the paper's validation lets 9 ellipses through (b 4-6 px, a/b up to 3.6, rho
  // 0.044-0.068), the defaults 1.
  int loose_total = 0, strict_total = 0;
  for (double sigma : {3.0, 4.0, 5.0}) {
    for (unsigned seed = 1; seed <= 8; ++seed) {
      const cv::Mat img = cloud_texture({640, 360}, sigma, seed);
      loose_total += int(detect_ellipses(img, paper).size());
      strict_total += int(detect_ellipses(img).size());
    }
  }
  EXPECT_GE(loose_total, 6) << "the textures no longer hold ellipse-like outlines: test is void";
  EXPECT_LE(strict_total, 2);

  // True ellipses on such a texture (b 7-30 px, a/b 1-3) all pass the checks.
  cv::Mat img = cloud_texture({640, 360}, 4.0, 1);
  img = img / 2 + 64;  // texture in [64, 191]
  const std::vector<Ellipse> truth = {
      make_ellipse(100.4, 90.6, 40, 30, 0.3), make_ellipse(260.7, 100.2, 21, 7, -0.6),
      make_ellipse(420.3, 80.8, 25, 25, 0.0), make_ellipse(560.5, 100.3, 30, 10, 1.1),
      make_ellipse(200.2, 260.9, 12, 8, 0.4), make_ellipse(420.6, 260.1, 60, 35, -0.2)};
  for (size_t i = 0; i < truth.size(); ++i) fill_ellipse(img, truth[i], i % 2 ? 250 : 10);
  add_noise(img, 2.0, 23);
  const auto found = detect_ellipses(img);
  for (const Ellipse& g : truth) {
    const Ellipse* d = find_match(found, g);
    ASSERT_NE(d, nullptr) << "missed ellipse at " << g.cx << "," << g.cy;
    EXPECT_GE(d->normal_coverage, 0.55);
    EXPECT_LT(d->gradient_deviation, 0.15);
  }
}

TEST(ArcLink, APixelStepAcrossATwoPixelGapStillLinks) {
  // Recorded in rubberwhale1 (make eval-photos): the top of a toy disc's outline, broken at a
  // junction into two arcs whose ends are 2.2 px apart with a 1 px step. The gap's direction turns
  // 17 deg against the convexity (a quantisation effect), beyond the 15 deg tolerance.
  const cv::Point2f p1(210, 226), t1(0.987f, -0.160f), p0(212, 225), t0(0.999f, -0.040f);
  arc_link::Limits lim{20.0f, float(60 * M_PI / 180), float(15 * M_PI / 180), 0.7f};
  EXPECT_GE(arc_link::cost(p1, t1, p0, t0, lim), 0.0f);
  lim.end_uncertainty_px = 0;  // pixel end points taken as exact
  EXPECT_LT(arc_link::cost(p1, t1, p0, t0, lim), 0.0f);
  // The tolerance is for quantisation only: the same turn against the convexity across an
  // 8 px gap (a real back step, e.g. into another curve) is still refused.
  lim.end_uncertainty_px = 0.7f;
  const cv::Point2f far = p1 + 8.0f * cv::Point2f(0.819f, -0.574f);  // 26 deg back
  EXPECT_LT(arc_link::cost(p1, t1, far, t0, lim), 0.0f);
  // And a gap along the tangent links at the cost of its length (plus the tangents' turn).
  const cv::Point2f along = p1 + 8.0f * t1;
  EXPECT_NEAR(arc_link::cost(p1, t1, along, t1, lim), 8.0f, 1e-2f);
}

TEST(EllipseDetector, SingleSegmentArcsFindALargeDiscWhoseOutlineTicksBreak) {
  // A dark disc of r = 80-100 px whose outline 16 short ticks cross (alternately black and white,
  // like a dial's marks): the outline's contour breaks at each tick into pieces of about 30 px,
  // which Douglas-Peucker (eps 1.5 px) makes one segment each. 20 configurations (radius, ticks'
  // phase): measured 2 found without single-segment arcs, 13 with them. With them, one false
  // ellipse (r = 100, phase 0.3: 37 x 10 px, the disc's top arc closed by two ticks' ends).
  EllipseParams off;
  off.single_arc_min_px = 0;
  int found[2] = {}, false_pos[2] = {};
  for (const double r : {80.0, 85.0, 90.0, 95.0, 100.0}) {
    for (const double phase : {0.1, 0.3, 0.5, 0.7}) {
      cv::Mat img(240, 320, CV_8UC1, cv::Scalar(170));
      const cv::Point2d c(160.3, 120.56);
      cv::circle(img, cv::Point(int(c.x * 16), int(c.y * 16)), int(r * 16), cv::Scalar(60),
                 cv::FILLED, cv::LINE_AA, 4);
      constexpr int kTicks = 16;
      for (int k = 0; k < kTicks; ++k) {
        const double a = 2 * M_PI * (k + phase) / kTicks;
        const cv::Point2d u(std::cos(a), std::sin(a));
        const cv::Point2d p0 = c + (r - 8) * u, p1 = c + (r + 12) * u;
        cv::line(img, cv::Point(int(p0.x * 16), int(p0.y * 16)),
                 cv::Point(int(p1.x * 16), int(p1.y * 16)), cv::Scalar(k % 2 ? 255 : 0), 2,
                 cv::LINE_AA, 4);
      }
      cv::GaussianBlur(img, img, cv::Size(0, 0), 0.8);
      for (int d = 0; d < 2; ++d) {
        for (const Ellipse& e : EllipseDetector(d == 0 ? off : EllipseParams{}).detect(img)) {
          const bool hit = std::hypot(e.cx - c.x, e.cy - c.y) < 1.0 && std::fabs(e.a - r) < 2 &&
                           std::fabs(e.b - r) < 2;
          ++(hit ? found : false_pos)[d];
        }
      }
    }
  }
  EXPECT_LE(found[0], 4);
  EXPECT_GE(found[1], 10);
  EXPECT_EQ(false_pos[0], 0);
  EXPECT_LE(false_pos[1], 1);
}

TEST(EllipseDetector, APartialOutlineWithStrongEvidenceCounts) {
  // Discs with 55 % of their outline visible (the rest behind an object of the background's
  // grey): below the 60 % coverage, but fitted to a fraction of a pixel along their gradients.
  cv::Mat img(240, 640, CV_8UC1, cv::Scalar(60));
  std::vector<Ellipse> truth;
  for (int i = 0; i < 3; ++i) {
    const Ellipse g = make_ellipse(110.3 + 200 * i, 120.6, 45 + 5 * i, 38 + 3 * i, 0.2 * i);
    fill_ellipse(img, g, 200);
    truth.push_back(g);
  }
  // Visible: the parametric angles within +-99 deg of the right vertex (55 % of the outline).
  for (const Ellipse& g : truth) {
    const double c = std::cos(g.theta), s = std::sin(g.theta);
    const double t0 = 99 * M_PI / 180;
    std::vector<cv::Point> hide;
    for (int k = 0; k <= 40; ++k) {
      const double t = t0 + (2 * M_PI - 2 * t0) * k / 40;
      const double u = 1.3 * g.a * std::cos(t), v = 1.3 * g.b * std::sin(t);
      hide.emplace_back(int(std::lround(g.cx + c * u - s * v)),
                        int(std::lround(g.cy + s * u + c * v)));
    }
    hide.emplace_back(int(std::lround(g.cx)), int(std::lround(g.cy)));
    cv::fillConvexPoly(img, hide, cv::Scalar(60), cv::LINE_AA);
  }
  add_noise(img, 2.0, 31);
  const auto found = detect_ellipses(img);
  for (const Ellipse& g : truth) {
    const Ellipse* d = find_match(found, g);
    ASSERT_NE(d, nullptr) << "missed the partial ellipse at " << g.cx;
    EXPECT_LT(d->coverage, 0.6);
    EXPECT_GE(d->coverage, 0.5);
  }
  EllipseParams strict;
  strict.partial_max_residual = 0;  // partial outlines off: 60 % coverage, as the paper
  const auto strict_found = detect_ellipses(img, strict);
  for (const Ellipse& g : truth) EXPECT_EQ(find_match(strict_found, g), nullptr);
}

TEST(EllipseDetector, NoEllipsesWithoutEllipses) {
  EllipseDetector det;
  EXPECT_TRUE(det.detect(cv::Mat()).empty());
  EXPECT_TRUE(det.detect(cv::Mat(1, 1, CV_8UC1, cv::Scalar(3))).empty());
  EXPECT_TRUE(det.detect(cv::Mat(360, 640, CV_8UC1, cv::Scalar(0))).empty());
  EXPECT_TRUE(det.detect(cv::Mat(360, 640, CV_8UC1, cv::Scalar(255))).empty());

  cv::Mat noise(360, 640, CV_8UC1);
  cv::RNG(11).fill(noise, cv::RNG::UNIFORM, 0, 256);
  EXPECT_TRUE(det.detect(noise).empty());
  cv::Mat gnoise(360, 640, CV_8UC1, cv::Scalar(128));
  add_noise(gnoise, 20, 12);
  EXPECT_TRUE(det.detect(gnoise).empty());

  cv::Mat shapes(360, 640, CV_8UC1, cv::Scalar(128));
  cv::RNG rng(13);
  for (int i = 0; i < 25; ++i) {
    const cv::Point p(rng.uniform(0, 640), rng.uniform(0, 360));
    const cv::Point q(rng.uniform(0, 640), rng.uniform(0, 360));
    if (i % 3 == 0)
      cv::line(shapes, p, q, cv::Scalar(rng.uniform(0, 256)), rng.uniform(1, 4), cv::LINE_AA);
    else if (i % 3 == 1)
      cv::rectangle(shapes, p, p + cv::Point(rng.uniform(8, 80), rng.uniform(8, 80)),
                    cv::Scalar(rng.uniform(0, 256)), cv::FILLED, cv::LINE_AA);
    else {
      cv::RotatedRect r(cv::Point2f(p),
                        cv::Size2f(float(rng.uniform(10, 90)), float(rng.uniform(10, 60))),
                        float(rng.uniform(0, 180)));
      cv::Point2f c[4];
      r.points(c);
      std::vector<cv::Point> poly(c, c + 4);
      cv::fillConvexPoly(shapes, poly, cv::Scalar(rng.uniform(0, 256)), cv::LINE_AA);
    }
  }
  cv::GaussianBlur(shapes, shapes, cv::Size(0, 0), 1.0);
  add_noise(shapes, 3, 14);
  EXPECT_TRUE(det.detect(shapes).empty());
}

TEST(EllipseDetector, PointMapGivesTheEllipsesOfTheMappedImage) {
  // Raw image with known ellipses; the map is an affine transform (scale, shear, offset), so the
  // true ellipses in mapped coordinates are known exactly.
  cv::Mat raw(360, 640, CV_8UC1, cv::Scalar(90));
  const auto truth = known_ellipses();
  for (size_t i = 0; i < truth.size(); ++i) fill_ellipse(raw, truth[i], i % 2 ? 220 : 20);
  add_noise(raw, 2.0, 9);
  cv::Matx23d A(1.1, 0.08, -30.0, -0.05, 0.95, 12.0);
  cv::Mat map(raw.size(), CV_32FC2);
  for (int y = 0; y < raw.rows; ++y)
    for (int x = 0; x < raw.cols; ++x)
      map.at<cv::Point2f>(y, x) = cv::Point2f(float(A(0, 0) * x + A(0, 1) * y + A(0, 2)),
                                              float(A(1, 0) * x + A(1, 1) * y + A(1, 2)));
  EllipseDetector det;
  const auto mapped = det.detect(raw, nullptr, &map);
  // The same scene pre-transformed as an image.
  cv::Mat warped;
  cv::warpAffine(raw, warped, cv::Mat(A), cv::Size(720, 360), cv::INTER_LINEAR,
                 cv::BORDER_REPLICATE);
  const auto direct = det.detect(warped);
  // Ground truth in mapped coordinates: C' = A^-T C A^-1.
  Eigen::Matrix3d H;
  H << A(0, 0), A(0, 1), A(0, 2), A(1, 0), A(1, 1), A(1, 2), 0, 0, 1;
  const Eigen::Matrix3d Hi = H.inverse();
  for (const Ellipse& g : truth) {
    Ellipse gm;
    ASSERT_TRUE(ellipse_from_conic(Hi.transpose() * g.conic() * Hi, &gm));
    const Ellipse* m = find_match(mapped, gm);
    const Ellipse* d = find_match(direct, gm);
    ASSERT_NE(m, nullptr) << g.cx << "," << g.cy;
    ASSERT_NE(d, nullptr) << g.cx << "," << g.cy;
    EXPECT_LT(std::hypot(m->cx - gm.cx, m->cy - gm.cy), 0.5);
    EXPECT_LT(std::hypot(m->cx - d->cx, m->cy - d->cy), 0.7);
    EXPECT_NEAR(m->a, d->a, std::max(1.0, 0.03 * gm.a));
    EXPECT_NEAR(m->b, d->b, std::max(1.0, 0.03 * gm.b));
  }
  EXPECT_EQ(mapped.size(), truth.size());
}

TEST(EllipseDetector, SyntheticClutteredScenes) {
  EllipseDetector det;
  int truth = 0, hits = 0, false_pos = 0;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const auto scene = testing::make_scene(seed);
    const auto found = det.detect(scene.image);
    for (const Ellipse& g : scene.ellipses) {
      ++truth;
      hits += find_match(found, g) != nullptr;
    }
    for (const Ellipse& d : found) {
      bool ok = false;
      for (const Ellipse& g : scene.ellipses) ok |= testing::same_ellipse(d, g);
      false_pos += !ok;
    }
  }
  // These frames are hard (texture, lines crossing the shapes, rings with an H, b down to 6 px);
  // EdgeDrawing finds about 0.67 of them with 2.4 false ellipses per frame (bench/ellipse_bench).
  EXPECT_GE(hits, 0.7 * truth) << hits << "/" << truth;
  EXPECT_LE(false_pos, 9) << "in 6 frames";
}

// The landpad (shared/landpad.md) seen at 75 deg from its normal, far away: the outer circle's
// image has b ~ 7 px, the ring is about 1 px wide at the minor-axis ends, the H and the white
// square's border lie within a few pixels of it. Rendered by 8x8 supersampling of the pad's affine
// image (so the true outer ellipse is known exactly), blurred and noisy like the camera's frames.
cv::Mat render_oblique_pad(const Ellipse& outer, double background, unsigned seed) {
  constexpr int kSs = 8;
  cv::Mat big(240 * kSs, 320 * kSs, CV_8UC1);
  const double c = std::cos(outer.theta), s = std::sin(outer.theta);
  for (int y = 0; y < big.rows; ++y) {
    uint8_t* row = big.ptr<uint8_t>(y);
    for (int x = 0; x < big.cols; ++x) {
      const double px = (x + 0.5) / kSs - 0.5 - outer.cx, py = (y + 0.5) / kSs - 0.5 - outer.cy;
      const double u = (c * px + s * py) / outer.a, v = (-s * px + c * py) / outer.b;
      const double r = std::hypot(u, v), au = std::fabs(u), av = std::fabs(v);
      double g = background;
      if (au <= 1.25 && av <= 1.25) {
        g = 235;
        const bool ring = r >= 0.84 && r <= 1.0;
        const bool bars = au >= 0.15 && au <= 0.35 && av <= 0.55;
        const bool cross = au <= 0.15 && av <= 0.09;
        if (ring || bars || cross) g = 25;
      }
      row[x] = uint8_t(g);
    }
  }
  cv::Mat img;
  cv::resize(big, img, cv::Size(320, 240), 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(img, img, cv::Size(0, 0), 0.7);
  add_noise(img, 3.0, seed);
  return img;
}

// Smaller still (a = 20, b = 5.2 px): the ring's long sides are about a pixel wide and lie a
// pixel or two from the H; at the input's resolution no group of arcs validates, and the second
// pass (step 7: the rejected small candidate's region upsampled 2x) finds the outer edge.
TEST(EllipseDetector, SecondPassFindsSmallerThinRings) {
  for (const double theta : {0.0, 0.15}) {
    const Ellipse g = make_ellipse(160.3 + 3 * theta, 120.6, 20.0, 20.0 * 0.2588, theta);
    const cv::Mat img = render_oblique_pad(g, 170.0, unsigned(17 + 10 * theta + 170.0));
    // Single-segment arcs off: with them the first pass already finds this ring (next test).
    EllipseParams both_passes;
    both_passes.single_arc_min_px = 0;
    EllipseParams single = both_passes;
    single.refine_upsample = 0;
    EXPECT_EQ(find_match(EllipseDetector(single).detect(img), g), nullptr) << theta;
    EllipseStats st;
    const auto found = EllipseDetector(both_passes).detect(img, &st);
    EXPECT_GE(st.refine_regions, 1);
    const Ellipse* d = find_match(found, g);
    ASSERT_NE(d, nullptr) << theta;
    EXPECT_LT(std::hypot(d->cx - g.cx, d->cy - g.cy), 0.5) << theta;
    EXPECT_NEAR(d->b, g.b, 1.0) << theta;
    EXPECT_LT(angle_diff(d->theta, g.theta), 0.05) << theta;
    // With single-segment arcs (the default), the first pass alone finds it: the ring's long
    // sides are pieces of one segment each between the junctions with the H.
    EllipseParams first_with_single;
    first_with_single.refine_upsample = 0;
    const std::vector<Ellipse> first = EllipseDetector(first_with_single).detect(img);
    const Ellipse* f = find_match(first, g);
    ASSERT_NE(f, nullptr) << theta;
    // Measured: centre 0.26 / 0.06 px off, b 0.8 px long (the second pass's fit is closer).
    EXPECT_LT(std::hypot(f->cx - g.cx, f->cy - g.cy), 0.5) << theta;
    EXPECT_NEAR(f->b, g.b, 1.0) << theta;
    EXPECT_LT(angle_diff(f->theta, g.theta), 0.05) << theta;
  }
}

// The two-call form (a cascade's): detect_first_pass gives the first pass alone (no second-pass
// region run, the small ring not found), detect_second_pass then exactly what detect() gives,
// and nothing more after that.
TEST(EllipseDetector, FirstAndSecondPassCallsGiveWhatDetectGives) {
  const Ellipse g = make_ellipse(160.3, 120.6, 20.0, 20.0 * 0.2588, 0.0);
  const cv::Mat img = render_oblique_pad(g, 170.0, 187u);
  EllipseParams p;
  p.single_arc_min_px = 0;  // with them the first pass finds this ring (previous test)
  const std::vector<Ellipse> both = EllipseDetector(p).detect(img);
  ASSERT_NE(find_match(both, g), nullptr);
  EllipseDetector det(p);
  EllipseStats st;
  const std::vector<Ellipse> first = det.detect_first_pass(img, &st);
  EXPECT_EQ(find_match(first, g), nullptr);
  EXPECT_EQ(st.refine_regions, 0);
  const std::vector<Ellipse> second = det.detect_second_pass(&st);
  EXPECT_GE(st.refine_regions, 1);
  ASSERT_EQ(second.size(), both.size());
  for (size_t i = 0; i < both.size(); ++i) {
    EXPECT_EQ(second[i].cx, both[i].cx) << i;
    EXPECT_EQ(second[i].cy, both[i].cy) << i;
    EXPECT_EQ(second[i].a, both[i].a) << i;
    EXPECT_EQ(second[i].b, both[i].b) << i;
    EXPECT_EQ(second[i].theta, both[i].theta) << i;
  }
  EXPECT_EQ(st.ellipses, int(both.size()));
  EXPECT_TRUE(det.detect_second_pass().empty());
  // A new frame through detect() leaves no second pass pending either.
  det.detect(img);
  EXPECT_TRUE(det.detect_second_pass().empty());
}

// Thin rings at oblique views (issue 2's 5 <= b < 8 px bin): a = 27, b = 7 px, three angles on
// a dark and a bright background. The view at theta -0.3 on the bright background has no
// rejected group near the ring; the small contours along it propose its region to the second
// pass (step 7).
TEST(EllipseDetector, FindsSmallThinRingOfAnObliquePad) {
  // cos(75 deg) = 0.259: a = 27 px, b = 7 px.
  int found_count = 0, trials = 0;
  for (const double theta : {0.0, 0.15, -0.3}) {
    for (const double bg : {110.0, 170.0}) {
      const Ellipse g = make_ellipse(160.3 + 3 * theta, 120.6, 27.0, 27.0 * 0.2588, theta);
      const cv::Mat img = render_oblique_pad(g, bg, unsigned(17 + 10 * theta + bg));
      EllipseDetector det;
      const auto found = det.detect(img);
      const Ellipse* d = find_match(found, g);
      ++trials;
      if (d == nullptr) {
        ADD_FAILURE() << "missed the ring, theta " << theta << " background " << bg;
        continue;
      }
      ++found_count;
      EXPECT_LT(std::hypot(d->cx - g.cx, d->cy - g.cy), 0.5) << theta << " " << bg;
      EXPECT_NEAR(d->b, g.b, 1.0);
    }
  }
  EXPECT_EQ(found_count, trials);
}

TEST(EllipseDetector, ContourClustersKeepTheSmallThinRingAndAddNoClutterEllipses) {
  // Step 7 with refine_clusters: the same oblique pads are still found where they are, and the
  // clusters' regions add no ellipse to a plain background with a few straight bars.
  EllipseParams p;
  p.refine_clusters = true;
  for (const double theta : {0.0, 0.15, -0.3}) {
    const Ellipse g = make_ellipse(160.3 + 3 * theta, 120.6, 27.0, 27.0 * 0.2588, theta);
    const cv::Mat img = render_oblique_pad(g, 140.0, unsigned(31 + 10 * theta));
    EllipseDetector det(p);
    const auto found = det.detect(img);
    const Ellipse* d = find_match(found, g);
    ASSERT_NE(d, nullptr) << "theta " << theta;
    EXPECT_LT(std::hypot(d->cx - g.cx, d->cy - g.cy), 0.5) << theta;
    EXPECT_NEAR(d->b, g.b, 1.0);
  }
  cv::Mat bars(240, 320, CV_8U, cv::Scalar(150));
  for (int i = 0; i < 6; ++i)
    cv::rectangle(bars, cv::Rect(20 + 45 * i, 40 + 20 * (i % 3), 6 + 3 * i, 60), cv::Scalar(40),
                  cv::FILLED);
  EllipseDetector det(p);
  EXPECT_TRUE(det.detect(bars).empty());
}

// The oblique pad of b = 5.2 px motion-blurred by 9 px along x: Canny's edges of the 1 px ring
// break up and the second pass finds no edge-based ellipse. The dark-loop mask of the ring still
// holds its band, and the band's middle (its mean normalised radius per sector) scaled by
// 1 / 0.92 is the outer edge: centre within a pixel, axes within 8 % (measured: a 7 % long,
// b 4-5 % short; the edges of the same ring blurred by 8 px, where they still form an ellipse,
// give an a 11-14 % long).
TEST(EllipseDetector, DarkBandsGiveTheOuterEdgeOfABlurredThinRing) {
  for (const double theta : {-0.2, 0.1}) {
    const Ellipse g = make_ellipse(160.3 + 3 * theta, 120.6, 20.0, 20.0 * 0.2588, theta);
    cv::Mat img = render_oblique_pad(g, 150.0, unsigned(41 + 10 * theta));
    cv::blur(img, img, cv::Size(9, 1));
    for (const bool bands : {false, true}) {
      EllipseParams p = paper_validation(EllipseParams{});
      p.refine_dark_loop_min_contrast = 12.0;
      p.refine_dark_band_scale = bands ? 1.0 / 0.92 : 0.0;
      EllipseDetector det(p);
      det.detect_first_pass(img);
      const auto found = det.detect_second_pass(nullptr, 4);
      const Ellipse* d = find_match(found, g);
      if (!bands) {
        EXPECT_EQ(d, nullptr) << theta;
        continue;
      }
      ASSERT_NE(d, nullptr) << theta;
      EXPECT_LT(std::hypot(d->cx - g.cx, d->cy - g.cy), 1.0) << theta;
      EXPECT_NEAR(d->a / g.a, 1.0, 0.08) << theta;
      EXPECT_NEAR(d->b / g.b, 1.0, 0.08) << theta;
      EXPECT_LT(angle_diff(d->theta, g.theta), 0.05) << theta;
    }
  }
}

TEST(EllipseParams, Validate) {
  EXPECT_EQ(EllipseParams{}.validate(), "");
  EllipseParams p;
  p.dp_epsilon_px = 0;
  EXPECT_NE(p.validate(), "");
  p = {};
  p.blur_ksize = 4;
  EXPECT_NE(p.validate(), "");
  p = {};
  p.min_coverage = 1.5;
  EXPECT_NE(p.validate(), "");
  p = {};
  p.refine_dark_band_scale = -1.0;
  EXPECT_NE(p.validate(), "");
  p.refine_dark_band_scale = 1.0 / 0.92;
  EXPECT_EQ(p.validate(), "");
  p = {};
  p.single_arc_min_px = -1;
  EXPECT_NE(p.validate(), "");
  p.single_arc_min_px = 0;  // off
  EXPECT_EQ(p.validate(), "");
  p.single_arc_min_sagitta_px = 0;
  EXPECT_NE(p.validate(), "");
}

}  // namespace
}  // namespace alight
