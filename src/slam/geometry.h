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
  /// Std (deg) of the relative rotation measured by the IMU (R_hint_c1_c0), per axis: the
  /// essential matrix's pose is refined under it as a prior. Forward motion seen through a
  /// narrow view confounds a small rotation with a sideways translation: on the simulator's
  /// approach flights the essential matrix alone put the rotation up to 2 deg and the direction
  /// of motion up to 25 deg off (1.6 deg of parallax), where the navdata attitude is good to a
  /// few tenths of a degree.
  double rotation_prior_std_deg = 0.4;
  double sampson_huber_px = 1.0;  ///< robust loss of that refinement (Sampson distance), pixels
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
/// decompositions with the most points in front, refined (if R_hint_c1_c0 is given) by the
/// Sampson distances of its inliers with the measured rotation as a prior, then triangulation
/// with cheirality, reprojection and parallax checks. t_hint_c0: the camera's displacement
/// direction in view 0's frame; R_hint_c1_c0: the rotation from view 0's camera axes to view 1's.
TwoViewResult two_view_initialize(const std::vector<Eigen::Vector2d>& xn0, const std::vector<Eigen::Vector2d>& xn1,
                                  const TwoViewParams& params,
                                  const std::optional<Eigen::Vector3d>& t_hint_c0 = std::nullopt,
                                  const std::optional<Eigen::Matrix3d>& R_hint_c1_c0 = std::nullopt);

/// The two-view pose (R, t with |t| = 1: x1 ~ R x0 + t depth-free) that minimises the robust
/// Sampson distances of the correspondences `use` plus the rotation's deviation from R_prior
/// over prior_std_rad, starting from (R, t). Returns false if the solver failed (R, t unchanged).
bool refine_two_view(const std::vector<Eigen::Vector2d>& xn0, const std::vector<Eigen::Vector2d>& xn1,
                     const std::vector<bool>& use, const Eigen::Matrix3d& R_prior, double prior_std_rad,
                     double f_px, double huber_px, Eigen::Matrix3d& R, Eigen::Vector3d& t);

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
