#pragma once
// The forward camera's tilt against its nominal mount, estimated online from the landpad.
//
// The pad lies level, so the normal of its plane, which the conic pose measures in the camera
// frame (PadDetection::normal_cam, pad -> camera side), is the world's up direction seen by the
// camera as it really is mounted. The attitude (navdata) and the nominal mount predict that
// direction: u0 = R_cam0_body R_body_world (0, 0, 1). With the camera turned by a small rotation
// vector d about its own axes (ArdroneMountParams::front_misalignment_rad, R_body_cam =
// R_body_cam0 R(d)), n = R(d)^T u0 ~ u0 + u0 x d. For the forward camera u0 is about (0, -1, 0)
// (camera y points down), so n - u0 ~ (-d_z, 0, d_x): the view's tilt (d_x) and roll (d_z) are
// measured, its turn about the vertical (d_y) is not. Each sighting gives one such pair; the
// estimate is their median (the conic's normal errs by ~0.5-1 deg per frame, more on grazing
// views, and a wrong disambiguation now and then errs by far more).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "alight/camera/mount.h"

namespace alight {

struct MountTiltParams {
  int min_sightings = 20;          ///< no estimate before this many accepted sightings
  double max_deviation_deg = 6.0;  ///< a sighting's normal farther than this from u0 is dropped
  double max_tilt_deg = 4.0;       ///< an estimate beyond this is not trusted (none is given)
  int max_kept = 400;              ///< the latest sightings kept for the median
  std::string validate() const;
};

class MountTiltEstimator {
 public:
  explicit MountTiltEstimator(MountTiltParams params = {});

  /// One sighting: the pad's unit normal in the camera frame (toward the camera), the body's
  /// attitude at the frame's capture (R_world_body) and the camera's nominal mount. False if it
  /// was dropped (not unit, behind, or too far from the prediction).
  bool add(const Eigen::Vector3d& normal_cam, const Eigen::Matrix3d& R_world_body,
           const CameraMount& nominal);

  /// The misalignment d [rad] (x: tilt, y: 0, unobservable, z: roll), once min_sightings
  /// were accepted and while it is within max_tilt_deg.
  std::optional<Eigen::Vector3d> misalignment_rad() const;

  /// nominal turned by the estimate (nominal itself without one).
  CameraMount corrected(const CameraMount& nominal) const;

  int accepted() const { return accepted_; }
  int dropped() const { return dropped_; }

 private:
  MountTiltParams params_;
  std::vector<double> tilt_, roll_;  ///< per sighting, rad (ring buffers of max_kept)
  size_t next_ = 0;
  int accepted_ = 0, dropped_ = 0;
};

}  // namespace alight
