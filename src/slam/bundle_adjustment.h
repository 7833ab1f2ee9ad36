#pragma once
// Bundle adjustment with Ceres (implementation detail): poses (quaternion + translation,
// T_cam_map) and points in the map frame, reprojection residuals in pixels with a Huber loss.

#include <Eigen/Geometry>
#include <vector>

namespace alight::slam {

struct BaObservation {
  int pose = 0, point = 0;
  Eigen::Vector2d xn = Eigen::Vector2d::Zero();  ///< ideal normalised coordinates
};

struct BaProblem {
  std::vector<Eigen::Isometry3d> T_cam_map;
  std::vector<bool> pose_fixed;
  std::vector<Eigen::Vector3d> points;
  std::vector<BaObservation> observations;
};

struct BaOptions {
  double f_px = 570.0;     ///< focal length: residuals in pixels
  double huber_px = 1.5;   ///< robust loss scale
  int max_iterations = 10;
  bool fix_points = false; ///< motion-only
};

struct BaSummary {
  double initial_rmse_px = 0.0, final_rmse_px = 0.0;  ///< all observations
  int iterations = 0;
  bool usable = false;
};

/// Refines the non-fixed poses and the points in place.
BaSummary bundle_adjust(BaProblem& problem, const BaOptions& options);

/// Per-observation reprojection error in pixels (after adjustment).
std::vector<double> reprojection_errors_px(const BaProblem& problem, double f_px);

}  // namespace alight::slam
