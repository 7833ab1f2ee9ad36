#include "alight/ellipse/ellipse.h"

#include <cmath>

#include "alight/core/conic.h"

namespace alight {

Eigen::Matrix3d Ellipse::conic() const {
  // (p - c)^T R diag(1/a^2, 1/b^2) R^T (p - c) - 1 (core/conic.h, eq. 3).
  return conic_from_ellipse({cx, cy, a, b, theta});
}

double Ellipse::perimeter() const {
  // Ramanujan (1914), first approximation.
  return M_PI * (3.0 * (a + b) - std::sqrt((3.0 * a + b) * (a + 3.0 * b)));
}

bool ellipse_from_conic(const Eigen::Matrix3d& C, Ellipse* out) {
  const std::optional<EllipseGeometry> g = alight::ellipse_from_conic(C);
  if (!g) return false;
  out->cx = g->cx;
  out->cy = g->cy;
  out->a = g->a;
  out->b = g->b;
  out->theta = g->theta;
  return true;
}

}  // namespace alight
