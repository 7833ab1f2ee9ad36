#pragma once
// ElliFit: unconstrained, non-iterative, least-squares geometric ellipse fitting.
//   D. K. Prasad, M. K. H. Leung, C. Quek, "ElliFit: An unconstrained, non-iterative, least squares
//   based geometric ellipse fitting method", Pattern Recognition 46(5):1449-1465, 2013.
//
// The ellipse (x0, y0, a, b, theta) is written, after dividing by the y^2 coefficient, as
//   P1 x^2 + 2 P2 x y + y^2 - 2 P3 x - 2 P4 y - P5 = 0,
// which is linear in the five unknowns Phi = (P1..P5) that map one-to-one to the geometric
// parameters (the paper's eqs. for Phi in terms of x0, y0, a, b, theta). Least squares on
// [x^2, 2xy, -2x, -2y, -1] Phi = -y^2 needs no constraint and no iteration.
//
// Residual rho (the paper's threshold 0.075, approach-and-landing.md sec. 4.1):
//   rho = sqrt(mean_i d_i^2) / sqrt(a b),
// d_i the Sampson (first-order orthogonal) distance of point i to the fitted conic,
//   d_i = |Q(p_i)| / |grad Q(p_i)|.
// It is scale invariant: rho = 0.075 means an RMS geometric error of 7.5 % of the mean radius.

#include <cmath>
#include <opencv2/core/types.hpp>
#include <optional>
#include <span>

#include "alight/ellipse/ellipse.h"

namespace alight {

/// Fits an ellipse to points (pixels). Returns nullopt for fewer than 6 points, degenerate
/// (collinear, coincident) input, or when the least-squares conic is not a real ellipse; never
/// returns NaN. Sets residual (rho), support = number of points, coverage = 0.
std::optional<Ellipse> ellifit(std::span<const cv::Point2f> pts);

/// ellifit(pts) for a caller that keeps only fits with rho < max_residual and RMS Sampson
/// distance rho sqrt(a b) < max_rms_px [px]: nullopt also for fits that clearly miss either (told
/// from the conic's determinant, before its conversion to centre, axes and angle). Any other
/// result equals ellifit(pts) exactly.
std::optional<Ellipse> ellifit_within(std::span<const cv::Point2f> pts, double max_residual,
                                      double max_rms_px);

/// The least-squares circle through pts (Kasa's algebraic fit, x^2 + y^2 + D x + E y + F = 0
/// linear in D, E, F, on coordinates centred on the points' mean), as an Ellipse with a = b = r,
/// theta = 0, residual the RMS radial distance over r (rho's scale) and support = number of
/// points. A short arc's circle extrapolates better than its ellipse, which has two more degrees
/// of freedom. nullopt for fewer than 3 points or collinear ones.
std::optional<Ellipse> circle_fit(std::span<const cv::Point2f> pts);

/// Sampson distance [px] of p to the ellipse (first-order geometric distance).
double sampson_distance(const Ellipse& e, double x, double y);

/// sampson_distance to one ellipse for many points: its axis frame (cos, sin of theta, inverse
/// squared semi-axes) is computed once instead of per point; same arithmetic, same values.
class SampsonDistance {
 public:
  explicit SampsonDistance(const Ellipse& e);
  /// Distance of (x, y) [px]: |q| / |grad q| with q = u^2/a^2 + v^2/b^2 - 1 in the axis frame
  /// (the centre distance where the gradient vanishes).
  double operator()(double x, double y) const {
    const double dx = x - cx_, dy = y - cy_;
    const double u = c_ * dx + s_ * dy, v = -s_ * dx + c_ * dy;
    const double q = u * u * ia2_ + v * v * ib2_ - 1.0;
    const double gu = 2.0 * u * ia2_, gv = 2.0 * v * ib2_;
    const double g = std::sqrt(gu * gu + gv * gv);
    return g > 1e-12 ? std::fabs(q) / g : std::sqrt(dx * dx + dy * dy);
  }

 private:
  double c_, s_, cx_, cy_, ia2_, ib2_;
};

/// Angular coverage of e by the points within inlier_px (Sampson distance): the fraction of
/// `bins` equal bins of the parametric angle that hold at least one inlier. *support receives the
/// number of inliers if not null; *normal_coverage, if not null, the same fraction over bins of
/// the direction of e's normal at the inliers (see Ellipse::normal_coverage).
double ellipse_coverage(const Ellipse& e, std::span<const cv::Point2f> pts, double inlier_px,
                        int* support = nullptr, int bins = 36, double* normal_coverage = nullptr);

/// Mean |sin| of the angle between normals[i] (the edge's own normal at pts[i], e.g. the image
/// gradient's direction; any length, zero = unknown) and e's normal at pts[i], over the points
/// within inlier_px of e (Sampson distance) with a known normal; 1 if there is none. Edge pixels
/// that lie on e but run across it (texture, a corner's other side) raise it.
double gradient_deviation(const Ellipse& e, std::span<const cv::Point2f> pts,
                          std::span<const cv::Point2f> normals, double inlier_px);

}  // namespace alight
