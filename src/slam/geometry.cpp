#include "geometry.h"

#include <Eigen/SVD>
#include <algorithm>
#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace alight::slam {

std::optional<Eigen::Vector3d> triangulate(const Eigen::Isometry3d& T_c0_map, const Eigen::Vector2d& xn0,
                                           const Eigen::Isometry3d& T_c1_map, const Eigen::Vector2d& xn1) {
  // DLT: x (P row 3) - (P row 1) = 0, y (P row 3) - (P row 2) = 0 for each view.
  const Eigen::Matrix<double, 3, 4> P0 = T_c0_map.matrix().topRows<3>();
  const Eigen::Matrix<double, 3, 4> P1 = T_c1_map.matrix().topRows<3>();
  Eigen::Matrix4d A;
  A.row(0) = xn0.x() * P0.row(2) - P0.row(0);
  A.row(1) = xn0.y() * P0.row(2) - P0.row(1);
  A.row(2) = xn1.x() * P1.row(2) - P1.row(0);
  A.row(3) = xn1.y() * P1.row(2) - P1.row(1);
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (std::abs(X[3]) < 1e-12) return std::nullopt;
  return Eigen::Vector3d(X.head<3>() / X[3]);
}

double parallax_rad(const Eigen::Isometry3d& T_c0_map, const Eigen::Isometry3d& T_c1_map,
                    const Eigen::Vector3d& p_map) {
  const Eigen::Vector3d c0 = -(T_c0_map.linear().transpose() * T_c0_map.translation());
  const Eigen::Vector3d c1 = -(T_c1_map.linear().transpose() * T_c1_map.translation());
  const Eigen::Vector3d a = (p_map - c0).normalized(), b = (p_map - c1).normalized();
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0));
}

double reprojection_error_px(const Eigen::Isometry3d& T_cam_map, const Eigen::Vector3d& p_map,
                             const Eigen::Vector2d& xn, double f_px) {
  const Eigen::Vector3d pc = T_cam_map * p_map;
  if (pc.z() <= 1e-6) return std::numeric_limits<double>::infinity();
  return f_px * (pc.head<2>() / pc.z() - xn).norm();
}

namespace {
// The Sampson distance (pixels) of one correspondence under E = [t]x R, R = exp(w) R_prior.
struct SampsonCost {
  SampsonCost(const Eigen::Vector2d& x0, const Eigen::Vector2d& x1, const Eigen::Matrix3d& R_prior, double f_px)
      : x1_(x1), R_prior_(R_prior), f_px_(f_px) {
    rx0_ = R_prior * Eigen::Vector3d(x0.x(), x0.y(), 1.0);
  }
  template <typename T>
  bool operator()(const T* w, const T* t, T* residual) const {
    const T y[3] = {T(rx0_.x()), T(rx0_.y()), T(rx0_.z())};
    T r[3];  // R x0
    ceres::AngleAxisRotatePoint(w, y, r);
    const T e0[3] = {t[1] * r[2] - t[2] * r[1], t[2] * r[0] - t[0] * r[2], t[0] * r[1] - t[1] * r[0]};  // E x0
    const T x1[3] = {T(x1_.x()), T(x1_.y()), T(1.0)};
    const T num = x1[0] * e0[0] + x1[1] * e0[1] + e0[2];
    // E^T x1 = R^T (x1 x t) = R_prior^T exp(-w) (x1 x t)
    const T c[3] = {x1[1] * t[2] - x1[2] * t[1], x1[2] * t[0] - x1[0] * t[2], x1[0] * t[1] - x1[1] * t[0]};
    const T mw[3] = {-w[0], -w[1], -w[2]};
    T q[3];
    ceres::AngleAxisRotatePoint(mw, c, q);
    T e1[2];
    for (int i = 0; i < 2; ++i) e1[i] = T(R_prior_(0, i)) * q[0] + T(R_prior_(1, i)) * q[1] + T(R_prior_(2, i)) * q[2];
    const T den = e0[0] * e0[0] + e0[1] * e0[1] + e1[0] * e1[0] + e1[1] * e1[1];
    residual[0] = T(f_px_) * num / sqrt(den + T(1e-18));
    return true;
  }
  Eigen::Vector3d rx0_;
  Eigen::Vector2d x1_;
  Eigen::Matrix3d R_prior_;
  double f_px_;
};

struct RotationPriorCost {
  explicit RotationPriorCost(double inv_std) : inv_std_(inv_std) {}
  template <typename T>
  bool operator()(const T* w, T* residual) const {
    for (int i = 0; i < 3; ++i) residual[i] = T(inv_std_) * w[i];
    return true;
  }
  double inv_std_;
};
}  // namespace

bool refine_two_view(const std::vector<Eigen::Vector2d>& xn0, const std::vector<Eigen::Vector2d>& xn1,
                     const std::vector<bool>& use, const Eigen::Matrix3d& R_prior, double prior_std_rad,
                     double f_px, double huber_px, Eigen::Matrix3d& R, Eigen::Vector3d& t) {
  if (!(prior_std_rad > 0) || use.size() < std::min(xn0.size(), xn1.size())) return false;
  // The unknown rotation as exp(w) R_prior, started at R.
  const Eigen::AngleAxisd start(R * R_prior.transpose());
  const Eigen::Vector3d w0 = start.angle() * start.axis(), t0 = t.normalized();
  double w[3] = {w0.x(), w0.y(), w0.z()};
  double tv[3] = {t0.x(), t0.y(), t0.z()};
  ceres::Problem problem;
  int n = 0;
  for (std::size_t i = 0; i < xn0.size() && i < xn1.size(); ++i) {
    if (!use[i]) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SampsonCost, 1, 3, 3>(
                                 new SampsonCost(xn0[i], xn1[i], R_prior, f_px)),
                             new ceres::HuberLoss(huber_px), w, tv);
    ++n;
  }
  if (n < 5) return false;
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RotationPriorCost, 3, 3>(
                               new RotationPriorCost(1.0 / prior_std_rad)),
                           nullptr, w);
  problem.SetManifold(tv, new ceres::SphereManifold<3>());
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 30;
  options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (!summary.IsSolutionUsable()) return false;
  const Eigen::Vector3d wv = Eigen::Map<const Eigen::Vector3d>(w);
  const double angle = wv.norm();
  const Eigen::Matrix3d dR = angle > 1e-15 ? Eigen::AngleAxisd(angle, wv / angle).toRotationMatrix()
                                           : Eigen::Matrix3d::Identity();
  R = dR * R_prior;
  t = Eigen::Map<const Eigen::Vector3d>(tv).normalized();
  return true;
}

TwoViewResult two_view_initialize(const std::vector<Eigen::Vector2d>& xn0, const std::vector<Eigen::Vector2d>& xn1,
                                  const TwoViewParams& params, const std::optional<Eigen::Vector3d>& t_hint_c0,
                                  const std::optional<Eigen::Matrix3d>& R_hint_c1_c0) {
  TwoViewResult r;
  const std::size_t n = xn0.size();
  r.points_c0.assign(n, std::nullopt);
  if (n < 8 || xn1.size() != n) {
    r.reason = "too few correspondences";
    return r;
  }
  std::vector<cv::Point2d> a(n), b(n);
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = {xn0[i].x(), xn0[i].y()};
    b[i] = {xn1[i].x(), xn1[i].y()};
  }
  // Step 1. Essential matrix, 5-point RANSAC on normalised coordinates (focal 1).
  cv::Mat mask;
  const cv::Mat E = cv::findEssentialMat(a, b, 1.0, cv::Point2d(0, 0), cv::RANSAC, 0.999,
                                         params.ransac_threshold_px / params.f_px, mask);
  if (E.empty() || E.rows != 3) {
    r.reason = "no essential matrix";
    return r;
  }
  // Step 2. The decomposition with the points in front of both cameras.
  cv::Mat R_cv, t_cv;
  cv::recoverPose(E.rowRange(0, 3), a, b, R_cv, t_cv, 1.0, cv::Point2d(0, 0), mask);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  cv::cv2eigen(R_cv, R);
  cv::cv2eigen(t_cv, t);
  if (t.norm() < 1e-9) {
    r.reason = "degenerate translation";
    return r;
  }
  t.normalize();
  if (R_hint_c1_c0 && params.rotation_prior_std_deg > 0) {
    std::vector<bool> use(n);
    for (std::size_t i = 0; i < n; ++i) use[i] = mask.at<uchar>(static_cast<int>(i)) != 0;
    refine_two_view(xn0, xn1, use, *R_hint_c1_c0, params.rotation_prior_std_deg * 3.14159265358979 / 180.0,
                    params.f_px, params.sampson_huber_px, R, t);
  }
  r.T_c1_c0.linear() = R;
  r.T_c1_c0.translation() = t;
  if (t_hint_c0 && t_hint_c0->norm() > 1e-9) {
    const Eigen::Vector3d c1_in_c0 = -(R.transpose() * t);
    const double angle = std::acos(std::clamp(c1_in_c0.dot(t_hint_c0->normalized()), -1.0, 1.0));
    if (angle > params.max_hint_angle_deg * 3.14159265358979 / 180.0) {
      r.reason = "motion disagrees with the navdata hint";
      return r;
    }
  }
  // Step 3. Triangulation with cheirality, reprojection and parallax checks.
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  std::vector<double> parallax;
  const double min_par = params.min_parallax_deg * 3.14159265358979 / 180.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!mask.at<uchar>(static_cast<int>(i))) continue;
    const auto p = triangulate(I, xn0[i], r.T_c1_c0, xn1[i]);
    if (!p) continue;
    if (reprojection_error_px(I, *p, xn0[i], params.f_px) > params.max_reprojection_px) continue;
    if (reprojection_error_px(r.T_c1_c0, *p, xn1[i], params.f_px) > params.max_reprojection_px) continue;
    const double par = parallax_rad(I, r.T_c1_c0, *p);
    if (par < min_par) continue;
    r.points_c0[i] = *p;
    parallax.push_back(par);
  }
  r.triangulated = static_cast<int>(parallax.size());
  if (!parallax.empty()) {
    std::nth_element(parallax.begin(), parallax.begin() + static_cast<std::ptrdiff_t>(parallax.size() / 2), parallax.end());
    r.median_parallax_deg = parallax[parallax.size() / 2] * 180.0 / 3.14159265358979;
  }
  if (r.triangulated < params.min_points) {
    r.reason = "too few points triangulated";
    return r;
  }
  r.ok = true;
  return r;
}

Eigen::Isometry3d exp_se3(const Eigen::Matrix<double, 6, 1>& xi) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d w = xi.head<3>();
  const double angle = w.norm();
  if (angle > 1e-12) T.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  T.translation() = xi.tail<3>();
  return T;
}

PoseRefineResult refine_pose(const Eigen::Isometry3d& T_cam_map_guess, const std::vector<Eigen::Vector3d>& p_map,
                             const std::vector<Eigen::Vector2d>& xn, double f_px, double huber_px,
                             double inlier_px, int iterations, const std::optional<RotationPrior>& rotation_prior,
                             const std::optional<PositionPrior>& position_prior) {
  PoseRefineResult out;
  Eigen::Isometry3d T = T_cam_map_guess;
  const double k = huber_px / f_px;  // Huber threshold in normalised units
  for (int it = 0; it < iterations; ++it) {
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    for (std::size_t i = 0; i < p_map.size(); ++i) {
      const Eigen::Vector3d pc = T * p_map[i];
      if (pc.z() <= 1e-6) continue;
      const double iz = 1.0 / pc.z();
      const Eigen::Vector2d e = pc.head<2>() * iz - xn[i];
      const double en = e.norm();
      if (en * f_px > 8.0 * inlier_px) continue;  // gross outlier: leave it out
      const double w = en <= k ? 1.0 : k / en;
      Eigen::Matrix<double, 2, 3> Jp;
      Jp << iz, 0, -pc.x() * iz * iz, 0, iz, -pc.y() * iz * iz;
      Eigen::Matrix3d skew;
      skew << 0, -pc.z(), pc.y(), pc.z(), 0, -pc.x(), -pc.y(), pc.x(), 0;
      Eigen::Matrix<double, 2, 6> J;
      J.leftCols<3>() = -Jp * skew;  // left perturbation: d(pc)/d(omega) = -[pc]x
      J.rightCols<3>() = Jp;
      H += w * J.transpose() * J;
      g += w * J.transpose() * e;
    }
    if (rotation_prior) {
      // Residual log(R R_prior^T) / std; for a left perturbation its Jacobian is ~I.
      const Eigen::AngleAxisd aa(T.linear() * rotation_prior->R_cam_map.transpose());
      const Eigen::Vector3d r = aa.angle() * aa.axis();
      // In the normalised-coordinate units of the image terms (1 / f per pixel).
      const double w = 1.0 / (rotation_prior->std_rad * rotation_prior->std_rad) / (f_px * f_px);
      H.topLeftCorner<3, 3>() += w * Eigen::Matrix3d::Identity();
      g.head<3>() += w * r;
    }
    if (position_prior) {
      // Residual c - c_prior with c = -R^T t; for a left perturbation dc/dv = -R^T, dc/domega ~ 0.
      const Eigen::Matrix3d Rt = T.linear().transpose();
      const Eigen::Vector3d r = -(Rt * T.translation()) - position_prior->c_map;
      const double w = 1.0 / (position_prior->std_units * position_prior->std_units) / (f_px * f_px);
      H.bottomRightCorner<3, 3>() += w * Eigen::Matrix3d::Identity();  // (-R^T)^T (-R^T) = I
      g.tail<3>() += w * (-Rt.transpose() * r);
    }
    const Eigen::Matrix<double, 6, 1> dx = H.ldlt().solve(-g);
    if (!dx.allFinite()) break;
    T = exp_se3(dx) * T;
    if (dx.norm() < 1e-9) break;
  }
  out.T_cam_map = T;
  out.inlier.assign(p_map.size(), false);
  double sq = 0;
  for (std::size_t i = 0; i < p_map.size(); ++i) {
    const double e = reprojection_error_px(T, p_map[i], xn[i], f_px);
    if (e <= inlier_px) {
      out.inlier[i] = true;
      ++out.inliers;
      sq += e * e;
    }
  }
  out.rmse_px = out.inliers > 0 ? std::sqrt(sq / out.inliers) : 0.0;
  return out;
}

std::optional<PoseRefineResult> solve_pnp(const std::vector<Eigen::Vector3d>& p_map, const std::vector<Eigen::Vector2d>& xn,
                                          double f_px, double ransac_px, double huber_px, double inlier_px,
                                          const std::optional<Eigen::Isometry3d>& guess, int min_inliers,
                                          const std::optional<RotationPrior>& rotation_prior,
                                          const std::optional<PositionPrior>& position_prior) {
  const int n = static_cast<int>(p_map.size());
  if (n < std::max(6, min_inliers)) return std::nullopt;
  // Fast path: the motion prediction is good enough when most points agree with it.
  std::optional<PoseRefineResult> from_guess;
  if (guess) {
    PoseRefineResult r = refine_pose(*guess, p_map, xn, f_px, huber_px, inlier_px, 8, rotation_prior, position_prior);
    if (r.inliers >= min_inliers && r.inliers >= 0.95 * n) return r;
    if (r.inliers >= min_inliers) from_guess = r;
  }
  std::vector<cv::Point3d> obj(n);
  std::vector<cv::Point2d> img(n);
  for (int i = 0; i < n; ++i) {
    obj[i] = {p_map[i].x(), p_map[i].y(), p_map[i].z()};
    img[i] = {xn[i].x(), xn[i].y()};
  }
  cv::Mat rvec, tvec;
  std::vector<int> inl;
  const bool ok = cv::solvePnPRansac(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec, false, 100,
                                     static_cast<float>(ransac_px / f_px), 0.99, inl, cv::SOLVEPNP_AP3P);
  if (!ok || static_cast<int>(inl.size()) < min_inliers) return from_guess;
  cv::Mat R_cv;
  cv::Rodrigues(rvec, R_cv);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  cv::cv2eigen(R_cv, R);
  cv::cv2eigen(tvec, t);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = t;
  PoseRefineResult r = refine_pose(T, p_map, xn, f_px, huber_px, inlier_px, 8, rotation_prior, position_prior);
  // Keep the guess's solution unless RANSAC's is clearly better: with distant points a small
  // translation across the view and a rotation explain the image almost equally well, and
  // switching between such solutions makes the track jump (continuity first).
  if (from_guess && from_guess->inliers >= 0.9 * r.inliers) return from_guess;
  return r;
}

}  // namespace alight::slam
