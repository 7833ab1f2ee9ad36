#include "bundle_adjustment.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>

namespace alight::slam {

namespace {

/// Reprojection residual in pixels: f (project(q * X + t) - xn), q as Eigen (x, y, z, w).
struct ReprojectionCost {
  ReprojectionCost(const Eigen::Vector2d& xn, double f) : xn_(xn), f_(f) {}
  template <typename T>
  bool operator()(const T* q, const T* t, const T* X, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> Q(q);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> tt(t), XX(X);
    const Eigen::Matrix<T, 3, 1> pc = Q * XX + tt;
    // Points behind the camera get a large but finite residual (keeps the solver stable).
    const T z = pc.z() > T(1e-6) ? pc.z() : T(1e-6);
    residual[0] = T(f_) * (pc.x() / z - T(xn_.x()));
    residual[1] = T(f_) * (pc.y() / z - T(xn_.y()));
    return true;
  }
  Eigen::Vector2d xn_;
  double f_;
};

}  // namespace

std::vector<double> reprojection_errors_px(const BaProblem& problem, double f_px) {
  std::vector<double> e(problem.observations.size());
  for (std::size_t i = 0; i < e.size(); ++i) {
    const auto& o = problem.observations[i];
    const Eigen::Vector3d pc = problem.T_cam_map[o.pose] * problem.points[o.point];
    e[i] = pc.z() <= 1e-6 ? 1e9 : f_px * (pc.head<2>() / pc.z() - o.xn).norm();
  }
  return e;
}

BaSummary bundle_adjust(BaProblem& problem, const BaOptions& options) {
  BaSummary s;
  const std::size_t np = problem.T_cam_map.size();
  std::vector<Eigen::Quaterniond> q(np);
  std::vector<Eigen::Vector3d> t(np);
  for (std::size_t i = 0; i < np; ++i) {
    q[i] = Eigen::Quaterniond(problem.T_cam_map[i].linear()).normalized();
    t[i] = problem.T_cam_map[i].translation();
  }
  auto rmse = [&] {
    const auto e = reprojection_errors_px(problem, options.f_px);
    double sq = 0;
    for (double v : e) sq += std::min(v, 100.0) * std::min(v, 100.0);
    return e.empty() ? 0.0 : std::sqrt(sq / static_cast<double>(e.size()));
  };
  s.initial_rmse_px = rmse();
  if (problem.observations.empty()) return s;

  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem cp(po);
  ceres::HuberLoss loss(options.huber_px);
  ceres::EigenQuaternionManifold quat_manifold;
  std::vector<bool> pose_used(np, false);
  for (const auto& o : problem.observations) {
    auto* cost = new ceres::AutoDiffCostFunction<ReprojectionCost, 2, 4, 3, 3>(new ReprojectionCost(o.xn, options.f_px));
    cp.AddResidualBlock(cost, &loss, q[o.pose].coeffs().data(), t[o.pose].data(), problem.points[o.point].data());
    pose_used[o.pose] = true;
  }
  for (std::size_t i = 0; i < np; ++i) {
    if (!pose_used[i]) continue;
    cp.SetManifold(q[i].coeffs().data(), &quat_manifold);
    if (problem.pose_fixed[i]) {
      cp.SetParameterBlockConstant(q[i].coeffs().data());
      cp.SetParameterBlockConstant(t[i].data());
    }
  }
  if (options.fix_points)
    for (auto& p : problem.points)
      if (cp.HasParameterBlock(p.data())) cp.SetParameterBlockConstant(p.data());

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = options.max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &cp, &summary);
  for (std::size_t i = 0; i < np; ++i) {
    problem.T_cam_map[i].linear() = q[i].normalized().toRotationMatrix();
    problem.T_cam_map[i].translation() = t[i];
  }
  s.iterations = static_cast<int>(summary.iterations.size());
  s.usable = summary.IsSolutionUsable();
  s.final_rmse_px = rmse();
  return s;
}

}  // namespace alight::slam
