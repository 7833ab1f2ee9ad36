#include "alight/ellipse/ellifit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace alight {
namespace {

std::vector<cv::Point2f> sample(const Ellipse& e, double t0, double t1, int n, double sigma,
                                unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<cv::Point2f> pts;
  const double c = std::cos(e.theta), s = std::sin(e.theta);
  for (int i = 0; i < n; ++i) {
    const double t = t0 + (t1 - t0) * i / (n - 1);
    const double u = e.a * std::cos(t), v = e.b * std::sin(t);
    pts.emplace_back(float(e.cx + c * u - s * v + (sigma > 0 ? noise(rng) : 0)),
                     float(e.cy + s * u + c * v + (sigma > 0 ? noise(rng) : 0)));
  }
  return pts;
}

Ellipse E(double cx, double cy, double a, double b, double theta) {
  Ellipse e;
  e.cx = cx;
  e.cy = cy;
  e.a = a;
  e.b = b;
  e.theta = theta;
  return e;
}

double angle_diff(double a, double b) {  // modulo pi
  double d = std::fmod(std::fabs(a - b), M_PI);
  return std::min(d, M_PI - d);
}

void expect_close(const Ellipse& f, const Ellipse& g, double c_tol, double ax_tol, double ang_tol) {
  EXPECT_NEAR(f.cx, g.cx, c_tol);
  EXPECT_NEAR(f.cy, g.cy, c_tol);
  EXPECT_NEAR(f.a, g.a, ax_tol);
  EXPECT_NEAR(f.b, g.b, ax_tol);
  if (g.a > 1.05 * g.b) {
    EXPECT_LT(angle_diff(f.theta, g.theta), ang_tol);
  }
}

const Ellipse kCases[] = {E(320, 180, 80, 40, 0.3),   E(50, 400, 30, 29, -1.2),
                          E(-20, 15, 200, 20, 1.5),   E(100, 100, 6, 4, 0.0),
                          E(1000, 600, 45, 12, -0.7), E(0, 0, 10, 10, 0.0)};

TEST(ElliFit, RecoversSampledConicsExactly) {
  for (const Ellipse& g : kCases) {
    auto f = ellifit(sample(g, 0, 2 * M_PI * 0.99, 60, 0, 1));
    ASSERT_TRUE(f.has_value());
    expect_close(*f, g, 1e-3, 1e-3, 1e-4);
    EXPECT_LT(f->residual, 1e-5);
  }
}

TEST(ElliFit, RecoversPartialArcsExactly) {
  for (const Ellipse& g : kCases) {
    for (double span : {M_PI / 2, M_PI, 1.5 * M_PI}) {
      auto f = ellifit(sample(g, 0.4, 0.4 + span, 40, 0, 2));
      ASSERT_TRUE(f.has_value()) << span;
      expect_close(*f, g, 2e-3 * g.a, 2e-3 * g.a, 1e-3);
    }
  }
}

TEST(ElliFit, ToleratesNoiseOnFullEllipses) {
  const Ellipse g = E(320, 180, 80, 40, 0.3);
  auto f = ellifit(sample(g, 0, 2 * M_PI, 300, 0.5, 3));
  ASSERT_TRUE(f.has_value());
  expect_close(*f, g, 0.15, 0.3, 0.01);
  // rho = RMS Sampson distance / sqrt(ab): about 0.5 / sqrt(3200).
  EXPECT_NEAR(f->residual, 0.5 / std::sqrt(80.0 * 40.0), 0.004);
  EXPECT_LT(f->residual, 0.075);
}

TEST(ElliFit, ToleratesNoiseOnHalfEllipses) {
  const Ellipse g = E(200, 150, 50, 30, -0.5);
  auto f = ellifit(sample(g, 0.2, 0.2 + M_PI, 150, 0.4, 4));
  ASSERT_TRUE(f.has_value());
  expect_close(*f, g, 1.5, 2.0, 0.06);
}

TEST(CircleFit, RecoversACircleFromAShortNoisyArcBetterThanElliFit) {
  // The case that motivated it (EllipseParams::completion_loose_band): a third of a disc's
  // outline, with pixel noise. The circle's two fewer degrees of freedom extrapolate to the rest
  // of the outline; ElliFit's do not.
  const Ellipse truth = E(396.4, 144.6, 28, 28, 0);
  double circle_worst = 0, ellifit_worst = 0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const auto pts = sample(truth, -1.1, 1.1, 60, 0.4, seed);  // 126 deg
    const auto c = circle_fit(pts);
    ASSERT_TRUE(c);
    EXPECT_EQ(c->a, c->b);
    EXPECT_EQ(c->support, 60);
    EXPECT_NEAR(c->residual * c->a, 0.4 * std::sqrt(2.0 / 3.0), 0.2);  // ~ the radial noise
    // The worst miss over the whole outline: the far side, 180 deg from the arc.
    const auto far_side = sample(truth, M_PI - 0.5, M_PI + 0.5, 11, 0, 0);
    const auto f = ellifit(pts);
    ASSERT_TRUE(f);
    for (const auto& q : far_side) {
      circle_worst = std::max(circle_worst, sampson_distance(*c, q.x, q.y));
      ellifit_worst = std::max(ellifit_worst, sampson_distance(*f, q.x, q.y));
    }
  }
  // Over 20 arcs: the circle within the strict completion band (1.5 x inlier_px 1.5 = 2.25 px;
  // measured 1.6 px), ElliFit beyond even the loose one (4 x 2.25 px; measured 32 px).
  EXPECT_LT(circle_worst, 2.25);
  EXPECT_GT(ellifit_worst, 9.0);
}

TEST(CircleFit, RefusesTooFewOrCollinearPoints) {
  EXPECT_FALSE(circle_fit(std::vector<cv::Point2f>{{0, 0}, {1, 1}}));
  EXPECT_FALSE(circle_fit(std::vector<cv::Point2f>{{0, 0}, {1, 1}, {2, 2}, {3, 3}}));
  EXPECT_FALSE(circle_fit(std::vector<cv::Point2f>{{5, 5}, {5, 5}, {5, 5}}));
  const auto c = circle_fit(std::vector<cv::Point2f>{{10, 0}, {0, 10}, {-10, 0}});
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->cx, 0, 1e-4);
  EXPECT_NEAR(c->cy, 0, 1e-4);
  EXPECT_NEAR(c->a, 10, 1e-4);
}

TEST(ElliFit, SmallPixelCircle) {
  // A radius-6 circle quantised to integer pixels, as an edge detector reports it.
  std::vector<cv::Point2f> pts;
  for (int i = 0; i < 40; ++i) {
    const double t = 2 * M_PI * i / 40;
    pts.emplace_back(std::round(30.3 + 6 * std::cos(t)), std::round(20.6 + 6 * std::sin(t)));
  }
  auto f = ellifit(pts);
  ASSERT_TRUE(f.has_value());
  EXPECT_NEAR(f->cx, 30.3, 0.3);
  EXPECT_NEAR(f->cy, 20.6, 0.3);
  EXPECT_NEAR(f->a, 6, 0.4);
  EXPECT_NEAR(f->b, 6, 0.4);
  EXPECT_LT(f->residual, 0.075);
}

TEST(ElliFit, DegenerateInputsGiveNoEllipseAndNoNaN) {
  EXPECT_FALSE(ellifit({}).has_value());
  std::vector<cv::Point2f> five = {{0, 0}, {1, 0}, {0, 1}, {2, 2}, {3, 1}};
  EXPECT_FALSE(ellifit(five).has_value());
  std::vector<cv::Point2f> same(20, cv::Point2f(5, 5));
  EXPECT_FALSE(ellifit(same).has_value());
  std::vector<cv::Point2f> line, vline, hyper;
  for (int i = 0; i < 30; ++i) {
    line.emplace_back(float(i), float(2 * i + 1));
    vline.emplace_back(7.f, float(i));
    const double t = -1.5 + 0.1 * i;
    hyper.emplace_back(float(10 * std::cosh(t)), float(5 * std::sinh(t)));
  }
  EXPECT_FALSE(ellifit(line).has_value());
  EXPECT_FALSE(ellifit(vline).has_value());
  auto h = ellifit(hyper);
  if (h) {  // if a (poor) ellipse comes out, its numbers are finite
    EXPECT_TRUE(std::isfinite(h->cx) && std::isfinite(h->a) && std::isfinite(h->residual));
  }
}

TEST(ElliFit, SquareIsNotAnEllipse) {
  std::vector<cv::Point2f> pts;
  for (int i = 0; i < 20; ++i) {
    pts.emplace_back(float(i), 0.f);
    pts.emplace_back(20.f, float(i));
    pts.emplace_back(float(20 - i), 20.f);
    pts.emplace_back(0.f, float(20 - i));
  }
  auto f = ellifit(pts);
  ASSERT_TRUE(f.has_value());
  EXPECT_GT(f->residual, 0.075);
}

TEST(ElliFit, WithinLimitsIsTheFitOrNothing) {
  // Fits meeting the limits are ellifit's exactly; fits clearly missing them give nothing.
  int kept = 0, dropped = 0;
  for (const Ellipse& g : kCases) {
    for (const double sigma : {0.0, 0.3, 2.0, 6.0}) {
      const auto pts = sample(g, 0.2, 0.2 + 2 * M_PI * 0.6, 80, sigma, 3);
      const auto full = ellifit(pts);
      for (const auto& [max_res, max_rms] : {std::pair{0.075, 1.5}, std::pair{0.02, 0.5}}) {
        const auto within = ellifit_within(pts, max_res, max_rms);
        const bool passes = full && full->residual < max_res &&
                            full->residual * std::sqrt(full->a * full->b) < max_rms;
        if (passes) {
          ASSERT_TRUE(within.has_value());
          EXPECT_EQ(within->cx, full->cx);
          EXPECT_EQ(within->cy, full->cy);
          EXPECT_EQ(within->a, full->a);
          EXPECT_EQ(within->b, full->b);
          EXPECT_EQ(within->theta, full->theta);
          EXPECT_EQ(within->residual, full->residual);
          ++kept;
        } else if (!within) {
          ++dropped;
        } else {  // only a fit within rounding of the limits may come back, and it is the full one
          ASSERT_TRUE(full.has_value());
          EXPECT_EQ(within->residual, full->residual);
        }
      }
    }
  }
  EXPECT_GT(kept, 0);
  EXPECT_GT(dropped, 0);
}

TEST(Ellipse, ConicRoundTrip) {
  for (const Ellipse& g : kCases) {
    const Eigen::Matrix3d C = g.conic();
    for (const auto& p : sample(g, 0, 6, 10, 0, 0)) {
      const Eigen::Vector3d x(p.x, p.y, 1);
      EXPECT_NEAR(x.dot(C * x), 0.0, 1e-4);
    }
    const Eigen::Vector3d c(g.cx, g.cy, 1);
    EXPECT_LT(c.dot(C * c), 0);  // negative inside
    Ellipse r;
    ASSERT_TRUE(ellipse_from_conic(-3.0 * C, &r));
    expect_close(r, g, 1e-6, 1e-6, 1e-8);
  }
  Ellipse r;
  EXPECT_FALSE(ellipse_from_conic(Eigen::Matrix3d::Identity(), &r));  // imaginary
  EXPECT_FALSE(ellipse_from_conic(Eigen::Matrix3d::Zero(), &r));
}

TEST(Ellipse, CoverageCountsInlierBins) {
  const Ellipse g = E(100, 100, 40, 20, 0.4);
  int support = 0;
  EXPECT_NEAR(ellipse_coverage(g, sample(g, 0, 2 * M_PI, 400, 0, 0), 1.0, &support), 1.0, 1e-9);
  EXPECT_EQ(support, 400);
  EXPECT_NEAR(ellipse_coverage(g, sample(g, 0.01, M_PI - 0.01, 200, 0, 0), 1.0), 0.5, 0.03);
  Ellipse big = g;
  big.a *= 2;
  big.b *= 2;
  EXPECT_EQ(ellipse_coverage(g, sample(big, 0, 2 * M_PI, 100, 0, 0), 1.0, &support), 0.0);
  EXPECT_EQ(support, 0);
}

TEST(Ellipse, NormalCoverageCountsTheEllipsesTurning) {
  // A circle: the normal direction is the parametric angle, so both coverages agree.
  const Ellipse c = E(50, 60, 30, 30, 0.2);
  double nc = -1;
  EXPECT_NEAR(ellipse_coverage(c, sample(c, 0.01, M_PI - 0.01, 200, 0, 0), 1.0, nullptr, 36, &nc),
              0.5, 0.03);
  EXPECT_NEAR(nc, 0.5, 0.03);
  // A 3:1 ellipse seen only along its two long sides (t in [45, 135] and [225, 315] deg): half of
  // the parametric angle, but its normal turns only from atan(3) = 71.6 to 108.4 deg on each side,
  // 2 x 36.9 deg of 360 = 0.205, plus at most one partly covered 10 deg bin at each of the four
  // range ends.
  const Ellipse g = E(200, 100, 60, 20, 0.4);
  auto sides = sample(g, M_PI / 4, 3 * M_PI / 4, 200, 0, 0);
  const auto other = sample(g, 5 * M_PI / 4, 7 * M_PI / 4, 200, 0, 0);
  sides.insert(sides.end(), other.begin(), other.end());
  EXPECT_NEAR(ellipse_coverage(g, sides, 1.0, nullptr, 36, &nc), 0.5, 0.06);
  EXPECT_GE(nc, 0.205 - 0.01);
  EXPECT_LE(nc, 0.205 + 4.0 / 36);
  // Its two tight ends instead: the other half of the parametric angle, 0.795 of the turning.
  auto ends = sample(g, -M_PI / 4, M_PI / 4, 200, 0, 0);
  const auto end2 = sample(g, 3 * M_PI / 4, 5 * M_PI / 4, 200, 0, 0);
  ends.insert(ends.end(), end2.begin(), end2.end());
  EXPECT_NEAR(ellipse_coverage(g, ends, 1.0, nullptr, 36, &nc), 0.5, 0.06);
  EXPECT_GE(nc, 0.795 - 0.01);
  EXPECT_LE(nc, 0.795 + 4.0 / 36);
}

TEST(Ellipse, GradientDeviationIsTheSineOfTheAngleToTheNormal) {
  const Ellipse g = E(200, 100, 60, 20, 0.4);
  const auto pts = sample(g, 0, 2 * M_PI, 360, 0, 0);
  // The exact normals, from the conic's gradient, at any length and on either side.
  const Eigen::Matrix3d C = g.conic();
  std::vector<cv::Point2f> normals, turned, unknown(pts.size(), cv::Point2f(0, 0));
  const double c30 = std::cos(M_PI / 6), s30 = std::sin(M_PI / 6);
  for (size_t i = 0; i < pts.size(); ++i) {
    const double nx = C(0, 0) * pts[i].x + C(0, 1) * pts[i].y + C(0, 2);
    const double ny = C(1, 0) * pts[i].x + C(1, 1) * pts[i].y + C(1, 2);
    const double k = (i % 2 ? 3.0 : -0.5) / std::hypot(nx, ny);
    normals.emplace_back(float(k * nx), float(k * ny));
    turned.emplace_back(float(k * (c30 * nx - s30 * ny)), float(k * (s30 * nx + c30 * ny)));
  }
  EXPECT_LT(gradient_deviation(g, pts, normals, 1.0), 1e-5);
  EXPECT_NEAR(gradient_deviation(g, pts, turned, 1.0), 0.5, 1e-5);  // sin 30 deg
  EXPECT_EQ(gradient_deviation(g, pts, unknown, 1.0), 1.0);         // no normal known
  Ellipse big = g;
  big.a *= 2;
  big.b *= 2;
  EXPECT_EQ(gradient_deviation(big, pts, normals, 1.0), 1.0);                     // no inlier
  EXPECT_EQ(gradient_deviation(g, pts, std::span(normals).first(10), 1.0), 1.0);  // sizes differ
}

TEST(Ellipse, SampsonDistanceForManyPointsIsThePerPointOne) {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int k = 0; k < 50; ++k) {
    Ellipse e;
    e.cx = 300 + 200 * U(rng);
    e.cy = 180 + 100 * U(rng);
    e.b = 3 + 40 * std::abs(U(rng));
    e.a = e.b * (1 + 3 * std::abs(U(rng)));
    e.theta = 3.2 * U(rng);
    const SampsonDistance dist(e);
    for (int i = 0; i < 40; ++i) {
      const double x = e.cx + 2 * e.a * U(rng), y = e.cy + 2 * e.a * U(rng);
      EXPECT_EQ(dist(x, y), sampson_distance(e, x, y));
    }
    EXPECT_EQ(dist(e.cx, e.cy), sampson_distance(e, e.cx, e.cy));  // zero gradient: centre
  }
  // On a circle the Sampson distance of a point 1 px outside, radially, is about 1 px.
  Ellipse c;
  c.cx = 10;
  c.cy = 20;
  c.a = c.b = 50;
  c.theta = 0.3;
  EXPECT_NEAR(SampsonDistance(c)(10 + 51 / std::sqrt(2.0), 20 + 51 / std::sqrt(2.0)), 1.0, 0.02);
}

}  // namespace
}  // namespace alight
