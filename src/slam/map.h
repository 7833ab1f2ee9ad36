#pragma once
// The SLAM's map (implementation detail): keyframes and map points in the map frame (the first
// keyframe's camera frame, OpenCV axes, map units). Observations are ideal normalised image
// coordinates (undistorted, x = X/Z, y = Y/Z).

#include <Eigen/Geometry>
#include <map>
#include <opencv2/core.hpp>
#include <unordered_map>
#include <vector>

#include "alight/core/time.h"

namespace alight::slam {

struct KeyframeFeature {
  Eigen::Vector2d px = Eigen::Vector2d::Zero();  ///< raw (distorted) pixel
  Eigen::Vector2d xn = Eigen::Vector2d::Zero();  ///< ideal normalised coordinates
  int point_id = -1;                             ///< map point, -1 if none (yet)
  bool has_descriptor = false;
};

struct Keyframe {
  int id = 0;
  TimeNs t_ns = 0;
  Eigen::Isometry3d T_cam_map = Eigen::Isometry3d::Identity();  ///< map -> camera
  std::vector<KeyframeFeature> features;
  cv::Mat descriptors;  ///< one ORB row (32 bytes) per feature; zero rows where none

  Eigen::Vector3d center_map() const { return -(T_cam_map.linear().transpose() * T_cam_map.translation()); }
};

struct PointObservation {
  int kf_id = 0;
  int feature = 0;  ///< index into the keyframe's features
};

struct MapPoint {
  int id = 0;
  Eigen::Vector3d p_map = Eigen::Vector3d::Zero();
  std::vector<PointObservation> observations;
  int descriptor_kf = -1, descriptor_feature = -1;  ///< where its representative descriptor lives
  int created_kf = 0;
};

struct Map {
  std::map<int, Keyframe> keyframes;  ///< by id, oldest first
  std::unordered_map<int, MapPoint> points;
  int next_kf_id = 0, next_point_id = 0;

  void clear() { *this = Map{}; }
  /// Removes one observation (and the keyframe feature's link); the point goes with its last two.
  void remove_observation(int point_id, int kf_id);
  /// Removes a point and every link to it.
  void remove_point(int point_id);
  /// Removes a keyframe and its observations (points left with < 2 observations go too).
  /// Returns how many points went with it.
  int remove_keyframe(int kf_id);
};

}  // namespace alight::slam
