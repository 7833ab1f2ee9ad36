#include "alight/camera/mount.h"

namespace alight {

CameraMount ardrone_mount(CameraId id, const ArdroneMountParams& p) {
  CameraMount m;
  Eigen::Matrix3d R_body_cam;
  if (id == CameraId::kFront) {
    // camera z = body x (forward), camera x = -body y (right), camera y = -body z (down)
    R_body_cam << 0, 0, 1,  //
        -1, 0, 0,           //
        0, -1, 0;
    m.T_body_cam.linear() = R_body_cam;
    m.T_body_cam.translation() = Eigen::Vector3d(p.front_x_m, 0.0, p.front_z_m);
  } else {
    // camera z = -body z (down), camera y = -body x (image top toward the nose),
    // camera x = -body y (image right = drone's right)
    R_body_cam << 0, -1, 0,  //
        -1, 0, 0,            //
        0, 0, -1;
    m.T_body_cam.linear() = R_body_cam;
    m.T_body_cam.translation() = Eigen::Vector3d(p.front_x_m - p.camera_spacing_m, 0.0, p.bottom_z_m);
  }
  // The misalignment turns the camera about its own axes: applied on the camera side.
  const Eigen::Vector3d& v =
      id == CameraId::kFront ? p.front_misalignment_rad : p.bottom_misalignment_rad;
  if (v.norm() > 0)
    m.T_body_cam.linear() =
        R_body_cam * Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix();
  return m;
}

}  // namespace alight
