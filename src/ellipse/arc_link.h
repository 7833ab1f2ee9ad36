#pragma once
// Step 5's rule for chaining two convex arcs across a gap (implementation header of the ellipse
// module, shared by detector.cpp and its tests).

#include <cmath>
#include <opencv2/core/types.hpp>

namespace alight::arc_link {

inline float cross(const cv::Point2f& a, const cv::Point2f& b) { return a.x * b.y - a.y * b.x; }
inline float norm(const cv::Point2f& a) { return std::sqrt(a.x * a.x + a.y * a.y); }
/// Signed angle turning from direction a to direction b [rad], (-pi, pi].
inline float turn_angle(const cv::Point2f& a, const cv::Point2f& b) {
  return std::atan2(cross(a, b), a.dot(b));
}

struct Limits {
  float max_gap_px;     ///< end point to start point [px]
  float max_turn_rad;   ///< end tangent to start tangent, with the convexity [rad]
  float back_turn_rad;  ///< tolerated turn against the convexity [rad]
  float
      end_uncertainty_px;  ///< end points are pixels: a gap's direction is known to atan(this/gap)
};

/// Cost of chaining an arc that ends at p1 with unit tangent t1 to one that starts at p0 with
/// unit tangent t0 (both arcs oriented to turn positively, pixels), or -1 if they cannot be one
/// convex curve: the gap is too long, the tangents turn too much, or the gap itself turns
/// against the convexity (beyond the tolerance, widened by the end points' own uncertainty).
inline float cost(const cv::Point2f& p1, const cv::Point2f& t1, const cv::Point2f& p0,
                  const cv::Point2f& t0, const Limits& lim) {
  const cv::Point2f g = p0 - p1;
  const float d = norm(g);
  if (d > lim.max_gap_px) return -1;
  const float tt = turn_angle(t1, t0);
  if (tt < -lim.back_turn_rad || tt > lim.max_turn_rad) return -1;
  if (d > 2.0f) {
    const cv::Point2f gu = g * (1.0f / d);
    const float tol = lim.back_turn_rad + std::atan(lim.end_uncertainty_px / d);
    if (turn_angle(t1, gu) < -tol || turn_angle(gu, t0) < -tol) return -1;
  }
  return d + 10.0f * std::fabs(tt);
}

}  // namespace alight::arc_link
