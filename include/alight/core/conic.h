#pragma once
// Image conics (paper eqs. 1-3): x^T C x = 0 with x = [u v 1]^T in pixels; the one conversion
// between a conic matrix and an ellipse's geometric parameters that every module uses (the
// detector's ElliFit, the pose, the renderer's ground truth).
//
// An ellipse is given by its centre (cx, cy), semi-axes a >= b (pixels) and theta (radians), the
// angle of the a axis from the image x axis toward y (OpenCV's convention).

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <optional>

#include "alight/core/rotation.h"

namespace alight {

/// Geometric parameters of an image ellipse (pixels, radians).
struct EllipseGeometry {
  double cx = 0.0;
  double cy = 0.0;
  double a = 0.0;      ///< semi-major axis, px
  double b = 0.0;      ///< semi-minor axis, px (b <= a)
  double theta = 0.0;  ///< angle of the a axis from image x toward y, rad, in (-pi/2, pi/2]
};

/// The conic matrix of an ellipse (eq. 3): C = M^T diag(1/a^2, 1/b^2, -1) M, M the rigid map from
/// pixels to the ellipse's own axes; x^T C x < 0 inside the ellipse. Precondition: a >= b > 0.
inline Eigen::Matrix3d conic_from_ellipse(const EllipseGeometry& e) {
  // M maps a pixel to the ellipse frame: (u', v') = R(-theta) (u - cx, v - cy).
  const double c = std::cos(e.theta), s = std::sin(e.theta);
  Eigen::Matrix3d M;
  M << c, s, -(c * e.cx + s * e.cy),  //
      -s, c, (s * e.cx - c * e.cy),   //
      0, 0, 1;
  const Eigen::Vector3d d(1.0 / (e.a * e.a), 1.0 / (e.b * e.b), -1.0);
  return M.transpose() * d.asDiagonal() * M;
}

/// The ellipse of a conic matrix, or nothing if C is not a real, non-degenerate ellipse (a
/// hyperbola, a parabola, a pair of lines, an imaginary ellipse, non-finite entries).
/// The overall scale and sign of C do not matter.
inline std::optional<EllipseGeometry> ellipse_from_conic(const Eigen::Matrix3d& C_in) {
  if (!C_in.allFinite()) return std::nullopt;
  const double norm = C_in.norm();
  if (!(norm > 0.0)) return std::nullopt;
  const Eigen::Matrix3d C = 0.5 * (C_in + C_in.transpose()) / norm;
  const Eigen::Matrix2d A = C.topLeftCorner<2, 2>();
  const Eigen::Vector2d bvec = C.topRightCorner<2, 1>();
  const double detA = A.determinant();
  // An ellipse needs a definite quadratic part (eq. 1: A C - B^2 > 0); parabolas and
  // hyperbolas fail here. The relative threshold also rejects near-parabolic conics.
  if (!(detA > 1e-14 * A.squaredNorm())) return std::nullopt;
  const Eigen::Vector2d centre = -A.inverse() * bvec;
  // Value at the centre: x^T C x = y^T A y + k for x = centre + y.
  const double k = C(2, 2) + bvec.dot(centre);
  // Real iff A / (-k) is positive definite (sign of trace(A) opposite to k).
  if (!(k * A.trace() < 0.0)) return std::nullopt;
  const Eigen::Matrix2d Mn = A / (-k);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(Mn);
  const double mu_small = es.eigenvalues()(0), mu_large = es.eigenvalues()(1);
  if (!(mu_small > 0.0)) return std::nullopt;
  EllipseGeometry e;
  e.cx = centre.x();
  e.cy = centre.y();
  e.a = 1.0 / std::sqrt(mu_small);
  e.b = 1.0 / std::sqrt(mu_large);
  const Eigen::Vector2d axis = es.eigenvectors().col(0);  // direction of the a axis
  double th = std::atan2(axis.y(), axis.x());
  if (th <= -kPi / 2) th += kPi;
  if (th > kPi / 2) th -= kPi;
  e.theta = th;
  if (!std::isfinite(e.a) || !std::isfinite(e.b) || !std::isfinite(e.cx) || !std::isfinite(e.cy))
    return std::nullopt;
  return e;
}

}  // namespace alight
