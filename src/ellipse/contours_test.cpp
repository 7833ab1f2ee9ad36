#include "alight/ellipse/contours.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <set>

namespace alight {
namespace {

std::vector<cv::Point2f> polyline(const std::vector<cv::Point2f>& corners, float step) {
  std::vector<cv::Point2f> pts;
  for (size_t i = 0; i + 1 < corners.size(); ++i) {
    const cv::Point2f d = corners[i + 1] - corners[i];
    const int n = std::max(1, int(std::ceil(cv::norm(d) / step)));
    for (int k = 0; k < n; ++k) pts.push_back(corners[i] + d * (float(k) / float(n)));
  }
  pts.push_back(corners.back());
  return pts;
}

TEST(DouglasPeucker, KeepsTheCornersOfAPolyline) {
  const std::vector<cv::Point2f> corners = {{0, 0}, {50, 0}, {50, 30}, {10, 60}};
  const auto pts = polyline(corners, 0.5f);
  std::vector<int> v;
  douglas_peucker(pts, 1.5, v);
  ASSERT_EQ(v.size(), 4u);
  for (size_t i = 0; i < 4; ++i) EXPECT_LT(cv::norm(pts[v[i]] - corners[i]), 1e-3);
}

TEST(DouglasPeucker, StraightLineWithSmallWiggleIsOneSegment) {
  std::vector<cv::Point2f> pts;
  for (int i = 0; i <= 100; ++i) pts.emplace_back(float(i), (i % 7 == 3) ? 1.2f : 0.f);
  std::vector<int> v;
  douglas_peucker(pts, 1.5, v);
  EXPECT_EQ(v, (std::vector<int>{0, 100}));
  v.clear();
  douglas_peucker(pts, 1.0, v);  // the bumps exceed eps = 1: all of them kept
  EXPECT_GT(v.size(), 10u);
}

TEST(DouglasPeucker, EveryPointWithinEpsilon) {
  std::vector<cv::Point2f> pts;
  for (int i = 0; i < 200; ++i) {
    const double t = 0.03 * i;
    pts.emplace_back(float(60 * std::cos(t)), float(40 * std::sin(t)));
  }
  std::vector<int> v;
  douglas_peucker(pts, 1.5, v);
  ASSERT_GE(v.size(), 3u);
  EXPECT_EQ(v.front(), 0);
  EXPECT_EQ(v.back(), 199);
  for (size_t k = 0; k + 1 < v.size(); ++k) {
    EXPECT_LT(v[k], v[k + 1]);
    const cv::Point2f a = pts[v[k]], b = pts[v[k + 1]];
    for (int i = v[k]; i <= v[k + 1]; ++i) {
      const double d = std::fabs((b - a).cross(pts[i] - a)) / cv::norm(b - a);
      EXPECT_LE(d, 1.5 + 1e-6);
    }
  }
}

TEST(DouglasPeucker, ClosedSquareHasFourCorners) {
  const std::vector<cv::Point2f> corners = {{10, 10}, {40, 10}, {40, 40}, {10, 40}, {10, 10.5}};
  auto pts = polyline(corners, 1.0f);
  std::vector<int> v;
  douglas_peucker_closed(pts, 1.5, v);
  EXPECT_EQ(v.size(), 4u);
}

TEST(LinkEdges, DrawnCircleIsOneClosedContour) {
  cv::Mat img = cv::Mat::zeros(100, 120, CV_8UC1);
  cv::circle(img, {60, 50}, 30, cv::Scalar(255), 1, cv::LINE_8);
  const int n_pixels = cv::countNonZero(img);
  std::vector<cv::Point> pts;
  std::vector<Contour> contours;
  cv::Mat scratch;
  link_edges(img, 10, pts, contours, scratch);
  ASSERT_EQ(contours.size(), 1u);
  EXPECT_TRUE(contours[0].closed);
  EXPECT_EQ(contours[0].size(), n_pixels);
  for (int i = contours[0].begin + 1; i < contours[0].end; ++i) {
    const cv::Point d = pts[i] - pts[i - 1];
    EXPECT_LE(std::max(std::abs(d.x), std::abs(d.y)), 1) << i;
  }
  std::set<std::pair<int, int>> unique;
  for (const auto& p : pts) unique.insert({p.x, p.y});
  EXPECT_EQ(int(unique.size()), n_pixels);
}

TEST(LinkEdges, OpenArcSeededInTheMiddleIsTracedBothWays) {
  cv::Mat img = cv::Mat::zeros(100, 120, CV_8UC1);
  // A U-shaped arc whose raster-first pixel is in its middle... and an upside-down one.
  cv::ellipse(img, {60, 30}, {40, 20}, 0, 0, 180, cv::Scalar(255), 1, cv::LINE_8);
  cv::ellipse(img, {60, 90}, {40, 20}, 0, 200, 340, cv::Scalar(255), 1, cv::LINE_8);
  std::vector<cv::Point> pts;
  std::vector<Contour> contours;
  cv::Mat scratch;
  link_edges(img, 10, pts, contours, scratch);
  ASSERT_EQ(contours.size(), 2u);
  for (const Contour& c : contours) {
    EXPECT_FALSE(c.closed);
    for (int i = c.begin + 1; i < c.end; ++i) {
      const cv::Point d = pts[i] - pts[i - 1];
      EXPECT_LE(std::max(std::abs(d.x), std::abs(d.y)), 1);
    }
  }
  // All pixels but a few orphans that the 8-connected trace steps over at staircase corners.
  EXPECT_GE(int(pts.size()), 0.95 * cv::countNonZero(img));
  EXPECT_LE(int(pts.size()), cv::countNonZero(img));
}

TEST(LinkEdges, JunctionsSplitAndShortPiecesAreDropped) {
  cv::Mat img = cv::Mat::zeros(100, 100, CV_8UC1);
  cv::line(img, {10, 50}, {90, 50}, cv::Scalar(255));  // a T junction
  cv::line(img, {50, 51}, {50, 90}, cv::Scalar(255));
  cv::line(img, {5, 5}, {9, 5}, cv::Scalar(255));  // 5 px: dropped
  std::vector<cv::Point> pts;
  std::vector<Contour> contours;
  cv::Mat scratch;
  link_edges(img, 10, pts, contours, scratch);
  ASSERT_EQ(contours.size(), 2u);
  int total = 0;
  for (const Contour& c : contours) {
    total += c.size();
    for (int i = c.begin + 1; i < c.end; ++i) {
      const cv::Point d = pts[i] - pts[i - 1];
      EXPECT_LE(std::max(std::abs(d.x), std::abs(d.y)), 1);
    }
  }
  EXPECT_EQ(total, 81 + 40);
  // The straight bar is one contour (the trace goes straight through the junction).
  EXPECT_TRUE(contours[0].size() == 81 || contours[1].size() == 81);
}

TEST(LinkEdges, EmptyAndTinyImages) {
  std::vector<cv::Point> pts;
  std::vector<Contour> contours;
  cv::Mat scratch;
  link_edges(cv::Mat::zeros(1, 1, CV_8UC1), 10, pts, contours, scratch);
  EXPECT_TRUE(contours.empty());
  link_edges(cv::Mat(40, 40, CV_8UC1, cv::Scalar(255)), 10, pts, contours, scratch);
  EXPECT_FALSE(contours.empty());  // a solid block still links without crashing
}

TEST(LinkEdges, OppositeGradientsStaySeparateContours) {
  // The two edges of a thin dark line, on adjacent rows: 8-connected, but their gradients point
  // away from each other (the line is darker than both sides).
  cv::Mat padded(22, 62, CV_8UC1, cv::Scalar(0));
  cv::Mat dx(20, 60, CV_16SC1, cv::Scalar(0)), dy(20, 60, CV_16SC1, cv::Scalar(0));
  for (int x = 5; x < 45; ++x) {
    padded.at<uint8_t>(10 + 1, x + 1) = 255;
    padded.at<uint8_t>(11 + 1, x + 1) = 255;
    dy.at<int16_t>(10, x) = -120;  // brighter above row 10
    dy.at<int16_t>(11, x) = 120;   // brighter below row 11
  }
  cv::Mat plain = padded.clone();
  std::vector<cv::Point> pts;
  std::vector<Contour> contours;
  link_edges_padded(padded, 10, pts, contours, &dx, &dy);
  ASSERT_EQ(contours.size(), 2u);
  for (const Contour& c : contours) {
    EXPECT_EQ(c.size(), 40);
    for (int i = c.begin; i < c.end; ++i) EXPECT_EQ(pts[i].y, pts[c.begin].y);
  }
  // Without the gradients the trace wanders between the rows.
  link_edges_padded(plain, 10, pts, contours);
  bool mixed = false;
  for (const Contour& c : contours)
    for (int i = c.begin; i < c.end; ++i) mixed |= pts[i].y != pts[c.begin].y;
  EXPECT_TRUE(mixed);
}

}  // namespace
}  // namespace alight
