#pragma once
// Where the AR.Drone 2.0's cameras sit on the body (REP-103 body frame: x forward, y left, z up).

#include <Eigen/Geometry>

#include "alight/camera/camera_model.h"

namespace alight {

/// Extrinsics of a camera on the body. T_body_cam maps camera-frame points (OpenCV: x right,
/// y down, z forward) into the body frame.
struct CameraMount {
  Eigen::Isometry3d T_body_cam = Eigen::Isometry3d::Identity();
};

/// Forward camera: 0.2 m ahead of the centre, looking along body x.
/// Bottom camera: s = 0.257 m behind the forward camera (the paper's eq. 18 displacement),
/// looking down, image top toward the nose.
struct ArdroneMountParams {
  double front_x_m = 0.20;          ///< forward camera position along body x
  double front_z_m = 0.0;           ///< forward camera height above the centre
  double camera_spacing_m = 0.257;  ///< s: forward camera tip to bottom camera centre
  double bottom_z_m = -0.02;        ///< bottom camera height (below the centre)
  /// Each camera's rotation away from its nominal mount, as a rotation vector in that camera's
  /// own frame (x: the view tilts up or down, y: it turns left or right, z: the image rolls)
  /// [rad]. Zero for the estimator, which assumes the nominal mount; the simulator draws one per
  /// run (SensorParams::camera_misalignment_std_deg), as a real hull's cameras are not mounted
  /// exactly.
  Eigen::Vector3d front_misalignment_rad = Eigen::Vector3d::Zero();
  Eigen::Vector3d bottom_misalignment_rad = Eigen::Vector3d::Zero();
};

CameraMount ardrone_mount(CameraId id, const ArdroneMountParams& p = {});

}  // namespace alight
