#pragma once
// The ellipse as alight passes it between stages: plain geometric parameters in pixels.

#include <Eigen/Core>

namespace alight {

/// An ellipse in image coordinates (pixels; x right, y down; origin at the centre of the top-left
/// pixel). For detections made with a point map (see detector.h) the frame is the map's target
/// frame, e.g. rectified pixels.
struct Ellipse {
  double cx = 0.0;     ///< centre x [px]
  double cy = 0.0;     ///< centre y [px]
  double a = 0.0;      ///< semi-major axis [px], a >= b
  double b = 0.0;      ///< semi-minor axis [px]
  double theta = 0.0;  ///< angle of the major axis from image x toward image y [rad], (-pi/2, pi/2]
                       ///< (OpenCV's convention, clockwise on screen)
  double residual =
      0.0;  ///< rho: RMS Sampson distance of the fitted points / sqrt(a b) (see ellifit.h)
  double coverage =
      0.0;  ///< fraction of the ellipse's parametric angle covered by inlier edge points, [0, 1]
  int support = 0;  ///< number of inlier edge points
  /// Fraction of the ellipse's normal direction covered by inliers, [0, 1]: the share of its
  /// turning that edges support. Equals coverage for a circle; lower for an elongated ellipse
  /// whose tight ends are missing (e.g. a leaf's two sides). 0 where not measured.
  double normal_coverage = 0.0;
  /// Mean |sin| of the angle between the image gradient and the ellipse's normal at the inliers,
  /// [0, 1]: 0 where the edges run along the ellipse. 0 where not measured.
  double gradient_deviation = 0.0;

  /// Conic matrix C with [x y 1] C [x y 1]^T = 0 on the ellipse, negative inside, normalised so
  /// that C(2,2) corresponds to the unit-circle form: x^T C x = |R^T (p - c)|_{diag(1/a^2,1/b^2)}
  /// - 1.
  Eigen::Matrix3d conic() const;

  /// Ramanujan's approximation of the circumference [px].
  double perimeter() const;
};

/// Geometric parameters of the ellipse whose conic is C (any scale/sign); false if C is not a real
/// ellipse. Fills cx, cy, a, b, theta only.
bool ellipse_from_conic(const Eigen::Matrix3d& C, Ellipse* out);

}  // namespace alight
