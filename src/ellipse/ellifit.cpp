// ElliFit (Prasad, Leung, Quek, Pattern Recognition 46(5), 2013), written from the paper's
// formulation: the ellipse equation divided by its y^2 coefficient is linear in
// Phi = (P1, P2, P3, P4, P5):
//   P1 x^2 + 2 P2 x y - 2 P3 x - 2 P4 y - P5 = -y^2                      (ElliFit's linear model)
// with, for the geometric parameters (x0, y0, a, b, theta),
//   P1 = (a^2 sin^2 + b^2 cos^2) / (a^2 cos^2 + b^2 sin^2) (ratio of the x^2 and y^2 coefficients),
//   P2 = xy coefficient / y^2 coefficient, P3 = P1 x0 + P2 y0, P4 = P2 x0 + y0, ...
// The least-squares Phi is converted back through the conic (ellipse_from_conic), which is the
// same one-to-one map as the paper's closed-form expressions.
#include "alight/ellipse/ellifit.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace alight {

namespace {

// atan2 approximation, |error| < 0.0015 rad: enough for 10-degree coverage bins.
inline float fast_atan2(float y, float x) {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float mx = std::max(ax, ay), mn = std::min(ax, ay);
  if (mx == 0.f) return 0.f;
  const float t = mn / mx;
  const float t2 = t * t;
  float r = ((-0.0464964749f * t2 + 0.15931422f) * t2 - 0.327622764f) * t2 * t + t;
  if (ay > ax) r = 1.57079637f - r;
  if (x < 0) r = 3.14159274f - r;
  if (y < 0) r = -r;
  return r;
}

struct AxisFrame {
  double c, s, cx, cy, ia2, ib2, ia, ib;
  explicit AxisFrame(const Ellipse& e)
      : c(std::cos(e.theta)),
        s(std::sin(e.theta)),
        cx(e.cx),
        cy(e.cy),
        ia2(1.0 / (e.a * e.a)),
        ib2(1.0 / (e.b * e.b)),
        ia(1.0 / e.a),
        ib(1.0 / e.b) {}
  // Sampson distance of (x, y); also the point's coordinates in the axis frame.
  double sampson(double x, double y, double* u_out = nullptr, double* v_out = nullptr) const {
    const double dx = x - cx, dy = y - cy;
    const double u = c * dx + s * dy, v = -s * dx + c * dy;
    const double q = u * u * ia2 + v * v * ib2 - 1.0;
    const double gu = 2.0 * u * ia2, gv = 2.0 * v * ib2;
    const double g = std::sqrt(gu * gu + gv * gv);
    if (u_out) *u_out = u;
    if (v_out) *v_out = v;
    return g > 1e-12 ? std::fabs(q) / g : std::sqrt(dx * dx + dy * dy);
  }
};

}  // namespace

namespace {

// The fit; with limits (max rho, max RMS Sampson distance [px]) a fit that cannot meet them is
// recognised before the conic's conversion to centre, axes and angle (the eigen decomposition).
std::optional<Ellipse> fit(std::span<const cv::Point2f> pts, const double* limits) {
  const size_t n = pts.size();
  if (n < 6) return std::nullopt;
  // Normalise for conditioning: centroid at 0, RMS distance 1 (one pass: sums of x, y, x^2 + y^2
  // relative to the first point, which keeps the subtraction well conditioned).
  const double x0 = pts[0].x, y0 = pts[0].y;
  double sx = 0, sy = 0, sr = 0;
  for (const auto& p : pts) {
    const double x = p.x - x0, y = p.y - y0;
    sx += x;
    sy += y;
    sr += x * x + y * y;
  }
  const double inv_n = 1.0 / double(n);
  const double ox = sx * inv_n, oy = sy * inv_n;
  const double r2 = sr * inv_n - ox * ox - oy * oy;
  if (!(r2 > 1e-8)) return std::nullopt;  // all points coincide
  const double s = 1.0 / std::sqrt(r2);
  const double mx = x0 + ox, my = y0 + oy;

  // Normal equations of [x^2, 2xy, -2x, -2y, -1] Phi = -y^2: every entry of A^T A and A^T b is
  // a moment sum x^i y^j (i + j <= 4) of the normalised points, accumulated in one pass.
  double m40 = 0, m31 = 0, m22 = 0, m13 = 0, m30 = 0, m21 = 0, m12 = 0, m03 = 0, m20 = 0, m11 = 0,
         m02 = 0, m10 = 0, m01 = 0;
  for (const auto& p : pts) {
    const double x = (p.x - mx) * s, y = (p.y - my) * s;
    const double xx = x * x, xy = x * y, yy = y * y;
    m40 += xx * xx;
    m31 += xx * xy;
    m22 += xx * yy;
    m13 += xy * yy;
    m30 += xx * x;
    m21 += xx * y;
    m12 += x * yy;
    m03 += yy * y;
    m20 += xx;
    m11 += xy;
    m02 += yy;
    m10 += x;
    m01 += y;
  }
  const double m00 = double(n);
  Eigen::Matrix<double, 5, 5> AtA;
  AtA << m40, 2 * m31, -2 * m30, -2 * m21, -m20,       //
      2 * m31, 4 * m22, -4 * m21, -4 * m12, -2 * m11,  //
      -2 * m30, -4 * m21, 4 * m20, 4 * m11, 2 * m10,   //
      -2 * m21, -4 * m12, 4 * m11, 4 * m02, 2 * m01,   //
      -m20, -2 * m11, 2 * m10, 2 * m01, m00;
  Eigen::Matrix<double, 5, 1> Atb;
  Atb << -m22, -2 * m13, 2 * m12, 2 * m03, m02;
  Eigen::LDLT<Eigen::Matrix<double, 5, 5>> ldlt(AtA);
  if (ldlt.info() != Eigen::Success) return std::nullopt;
  const auto d = ldlt.vectorD().cwiseAbs();
  if (!(d.minCoeff() > 1e-10 * d.maxCoeff())) return std::nullopt;  // rank deficient (a line)
  const Eigen::Matrix<double, 5, 1> phi = ldlt.solve(Atb);
  if (!phi.allFinite()) return std::nullopt;

  const double qa = phi(0), qb = phi(1), qd = -phi(2), qe = -phi(3), qf = -phi(4);
  // The RMS Sampson distance, the centre (cx, cy) where a point's gradient vanishes.
  auto sampson_sum = [&](double cx, double cy) {
    double sum = 0;
    for (const auto& p : pts) {
      const double x = (p.x - mx) * s, y = (p.y - my) * s;
      const double gx = qa * x + qb * y + qd, gy = qb * x + y + qe;
      const double q = x * (gx + qd) + y * (gy + qe) + qf;  // = x^T Q x in homogeneous form
      const double g2 = 4.0 * (gx * gx + gy * gy);
      sum += g2 > 1e-24 ? q * q / g2 : x * x + y * y - 2.0 * (x * cx + y * cy) + cx * cx + cy * cy;
    }
    return sum;
  };
  if (limits) {
    // For a real ellipse a b = |k| / sqrt(det A) (A the quadratic part, k the value at the
    // centre), so rho needs no eigen decomposition. Only fits that clearly fail (by more than
    // rounding) are dropped here; the others take the full path below, unchanged.
    const double det = qa - qb * qb;
    if (det > 0) {
      const double cx = -(qd - qb * qe) / det, cy = -(qa * qe - qb * qd) / det;
      const double k = qf + qd * cx + qe * cy;
      if (k * (qa + 1.0) < 0) {
        const double ab = std::fabs(k) / std::sqrt(det);
        const double rms = std::sqrt(sampson_sum(cx, cy) / double(n));  // normalised units
        constexpr double kMargin = 1.0 + 1e-6;
        if (rms / std::sqrt(ab) > kMargin * limits[0] || rms / s > kMargin * limits[1])
          return std::nullopt;
      }
    }
  }

  // Conic A x^2 + 2B xy + C y^2 + 2D x + 2E y + F with C = 1 (normalised coordinates).
  Eigen::Matrix3d Q;
  Q << phi(0), phi(1), -phi(2), phi(1), 1.0, -phi(3), -phi(2), -phi(3), -phi(4);
  Ellipse en;
  if (!ellipse_from_conic(Q, &en)) return std::nullopt;

  // rho: RMS Sampson distance / sqrt(a b), scale invariant, so computed in normalised units.
  // The Sampson distance |Q(p)| / |grad Q(p)| does not depend on the conic's scale, so it is
  // evaluated on the fitted coefficients directly.
  const double sum = sampson_sum(en.cx, en.cy);
  const double rho = std::sqrt(sum / double(n)) / std::sqrt(en.a * en.b);

  Ellipse e;
  e.cx = en.cx / s + mx;
  e.cy = en.cy / s + my;
  e.a = en.a / s;
  e.b = en.b / s;
  e.theta = en.theta;
  e.residual = rho;
  e.support = static_cast<int>(n);
  e.coverage = 0;
  if (!std::isfinite(e.cx) || !std::isfinite(e.cy) || !std::isfinite(e.a) || !std::isfinite(e.b) ||
      !std::isfinite(rho) || !(e.b > 0))
    return std::nullopt;
  return e;
}

}  // namespace

std::optional<Ellipse> ellifit(std::span<const cv::Point2f> pts) { return fit(pts, nullptr); }

std::optional<Ellipse> circle_fit(std::span<const cv::Point2f> pts) {
  const size_t n = pts.size();
  if (n < 3) return std::nullopt;
  double mx = 0, my = 0;
  for (const cv::Point2f& q : pts) {
    mx += q.x;
    my += q.y;
  }
  mx /= double(n);
  my /= double(n);
  // Normal equations of [x y 1] (D E F)^T = -(x^2 + y^2) in centred coordinates.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (const cv::Point2f& q : pts) {
    const double x = q.x - mx, y = q.y - my;
    const Eigen::Vector3d v(x, y, 1.0);
    A += v * v.transpose();
    rhs -= v * (x * x + y * y);
  }
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().cwiseAbs().minCoeff() > 1e-9 * A.trace()))
    return std::nullopt;  // collinear or coincident points
  const Eigen::Vector3d def = ldlt.solve(rhs);
  const double ux = -0.5 * def[0], uy = -0.5 * def[1];
  const double r2 = ux * ux + uy * uy - def[2];
  if (!(r2 > 0) || !std::isfinite(r2)) return std::nullopt;
  Ellipse c;
  c.cx = ux + mx;
  c.cy = uy + my;
  c.a = c.b = std::sqrt(r2);
  c.theta = 0;
  double ss = 0;
  for (const cv::Point2f& q : pts) {
    const double d = std::hypot(q.x - c.cx, q.y - c.cy) - c.a;
    ss += d * d;
  }
  c.residual = std::sqrt(ss / double(n)) / c.a;
  c.support = int(n);
  c.coverage = 0;
  return c;
}

std::optional<Ellipse> ellifit_within(std::span<const cv::Point2f> pts, double max_residual,
                                      double max_rms_px) {
  const double limits[2] = {max_residual, max_rms_px};
  return fit(pts, limits);
}

double sampson_distance(const Ellipse& e, double x, double y) { return AxisFrame(e).sampson(x, y); }

SampsonDistance::SampsonDistance(const Ellipse& e)
    : c_(std::cos(e.theta)),
      s_(std::sin(e.theta)),
      cx_(e.cx),
      cy_(e.cy),
      ia2_(1.0 / (e.a * e.a)),
      ib2_(1.0 / (e.b * e.b)) {}

double ellipse_coverage(const Ellipse& e, std::span<const cv::Point2f> pts, double inlier_px,
                        int* support, int bins, double* normal_coverage) {
  if (bins <= 0 || !(e.a > 0) || !(e.b > 0)) {
    if (support) *support = 0;
    if (normal_coverage) *normal_coverage = 0.0;
    return 0.0;
  }
  const AxisFrame f(e);
  uint64_t mask[4] = {0, 0, 0, 0};         // parametric angle, up to 256 bins
  uint64_t normal_mask[4] = {0, 0, 0, 0};  // normal direction
  bins = std::min(bins, 256);
  int inliers = 0;
  const float k = float(bins) / (2.0f * 3.14159265f);
  auto set = [&](uint64_t* m, float angle) {  // angle in (-pi, pi]
    const int bin = std::min(bins - 1, std::max(0, int((angle + 3.14159265f) * k)));
    m[bin >> 6] |= uint64_t{1} << (bin & 63);
  };
  for (const auto& p : pts) {
    double u, v;
    if (f.sampson(p.x, p.y, &u, &v) > inlier_px) continue;
    ++inliers;
    // (u/a, v/b) = (cos t, sin t) for the parametric angle t; the normal is (u/a^2, v/b^2).
    set(mask, fast_atan2(float(v * f.ib), float(u * f.ia)));
    if (normal_coverage) set(normal_mask, fast_atan2(float(v * f.ib2), float(u * f.ia2)));
  }
  if (support) *support = inliers;
  auto filled = [&](const uint64_t* m) {
    int n = 0;
    for (int i = 0; i < 4; ++i) n += __builtin_popcountll(m[i]);
    return double(n) / double(bins);
  };
  if (normal_coverage) *normal_coverage = filled(normal_mask);
  return filled(mask);
}

double gradient_deviation(const Ellipse& e, std::span<const cv::Point2f> pts,
                          std::span<const cv::Point2f> normals, double inlier_px) {
  if (!(e.a > 0) || !(e.b > 0) || normals.size() != pts.size()) return 1.0;
  const AxisFrame f(e);
  double sum = 0.0;
  int n = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    const double gx = normals[i].x, gy = normals[i].y;
    const double g = std::sqrt(gx * gx + gy * gy);
    if (!(g > 0)) continue;
    double u, v;
    if (f.sampson(pts[i].x, pts[i].y, &u, &v) > inlier_px) continue;
    // The ellipse's normal (u/a^2, v/b^2) in the axis frame, rotated back to the image.
    const double nu = u * f.ia2, nv = v * f.ib2;
    const double nx = f.c * nu - f.s * nv, ny = f.s * nu + f.c * nv;
    const double nn = std::sqrt(nx * nx + ny * ny);
    if (!(nn > 0)) continue;
    sum += std::fabs(nx * gy - ny * gx) / (nn * g);
    ++n;
  }
  return n > 0 ? sum / n : 1.0;
}

}  // namespace alight
