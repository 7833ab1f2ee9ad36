#pragma once
// Multi-view geometry for the SLAM (implementation detail). Image measurements are ideal
// normalised coordinates; errors are converted to pixels with the focal length `f_px`.
// Poses T_cam_map map map-frame points into the camera frame (OpenCV axes).

#include <Eigen/Geometry>
#include <optional>
#include <vector>

namespace alight::slam {

/// Linear (DLT) triangulation of one point seen in two views; nullopt if degenerate.
std::optional<Eigen::Vector3d> triangulate(const Eigen::Isometry3d& T_c0_map, const Eigen::Vector2d& xn0,
                                           const Eigen::Isometry3d& T_c1_map, const Eigen::Vector2d& xn1);

/// Angle (radians) between the two viewing rays of a point, seen from the two camera centres.
double parallax_rad(const Eigen::Isometry3d& T_c0_map, const Eigen::Isometry3d& T_c1_map,
                    const Eigen::Vector3d& p_map);

/// Reprojection error in pixels (infinite if the point is behind the camera).
double reprojection_error_px(const Eigen::Isometry3d& T_cam_map, const Eigen::Vector3d& p_map,
                             const Eigen::Vector2d& xn, double f_px);

struct TwoViewParams {
  double f_px = 570.0;               ///< focal length, to express thresholds in pixels
  double ransac_threshold_px = 1.0;  ///< essential-matrix RANSAC threshold
  double max_reprojection_px = 2.0;  ///< triangulated points beyond this are dropped
  double min_parallax_deg = 1.0;     ///< points with less parallax are dropped
  int min_points = 60;
  /// If the camera's motion direction is known (map = view 0 frame), the essential matrix's
  /// translation must lie within this angle of it.
  double max_hint_angle_deg = 45.0;
};

struct TwoViewResult {
  bool ok = false;
  const char* reason = "";
  Eigen::Isometry3d T_c1_c0 = Eigen::Isometry3d::Identity();  ///< |t| = 1 (map units)
  std::vector<std::optional<Eigen::Vector3d>> points_c0;      ///< per correspondence
  int triangulated = 0;
  double median_parallax_deg = 0.0;
};

/// Map initialisation from two views: essential matrix (5-point RANSAC), the pose among its four
/// decompositions with the most points in front, triangulation with cheirality, reprojection
/// and parallax checks. t_hint_c0: the camera's displacement direction in view 0's frame.
TwoViewResult two_view_initialize(const std::vector<Eigen::Vector2d>& xn0, const std::vector<Eigen::Vector2d>& xn1,
                                  const TwoViewParams& params,
                                  const std::optional<Eigen::Vector3d>& t_hint_c0 = std::nullopt);

struct PoseRefineResult {
  Eigen::Isometry3d T_cam_map = Eigen::Isometry3d::Identity();
  std::vector<bool> inlier;
  int inliers = 0;
  double rmse_px = 0.0;  ///< over the inliers
};

/// Motion-only refinement: Gauss-Newton over the 6-dof pose with Huber weights (pixels), then
/// inliers by a threshold.
/// Optional prior on the camera's rotation (e.g. from the navdata attitude), std in radians
/// per axis: it resolves the near-ambiguity of a small translation across the view and a
/// rotation when the points are distant.
struct RotationPrior {
  Eigen::Matrix3d R_cam_map = Eigen::Matrix3d::Identity();
  double std_rad = 0.005;
};

/// Optional prior on the camera centre (map units), e.g. the previous pose moved by the navdata
/// displacement since: with distant points a small translation is weakly observed, and a
/// frame-to-frame prior stops the pose jumping along the ambiguous directions.
struct PositionPrior {
  Eigen::Vector3d c_map = Eigen::Vector3d::Zero();
  double std_units = 0.01;
};

PoseRefineResult refine_pose(const Eigen::Isometry3d& T_cam_map_guess, const std::vector<Eigen::Vector3d>& p_map,
                             const std::vector<Eigen::Vector2d>& xn, double f_px, double huber_px,
                             double inlier_px, int iterations = 8,
                             const std::optional<RotationPrior>& rotation_prior = std::nullopt,
                             const std::optional<PositionPrior>& position_prior = std::nullopt);

/// Robust PnP: RANSAC (OpenCV) then refine_pose. nullopt when RANSAC finds no model.
std::optional<PoseRefineResult> solve_pnp(const std::vector<Eigen::Vector3d>& p_map, const std::vector<Eigen::Vector2d>& xn,
                                          double f_px, double ransac_px, double huber_px, double inlier_px,
                                          const std::optional<Eigen::Isometry3d>& guess, int min_inliers,
                                          const std::optional<RotationPrior>& rotation_prior = std::nullopt,
                                          const std::optional<PositionPrior>& position_prior = std::nullopt);

Eigen::Isometry3d exp_se3(const Eigen::Matrix<double, 6, 1>& xi);  ///< [rotation; translation]

}  // namespace alight::slam
