#include "alight/render/pad_truth.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <nlohmann/json.hpp>

#include "alight/core/conic.h"
#include "alight/core/pad_yaw.h"

namespace alight::render {

Eigen::Vector3d forward_in_cam(CameraId id) {
  return id == CameraId::kFront ? Eigen::Vector3d(0, 0, 1) : Eigen::Vector3d(0, -1, 0);
}

std::optional<ImageEllipse> ellipse_from_conic(const Eigen::Matrix3d& C) {
  const std::optional<EllipseGeometry> g = alight::ellipse_from_conic(C);
  if (!g) return std::nullopt;
  return ImageEllipse{g->cx, g->cy, g->a, g->b, rad2deg(g->theta)};
}

PadTruth pad_truth(const Scene& scene, const CameraInfo& cam, const Eigen::Isometry3d& T_world_cam,
                   CameraId id, int circle_samples) {
  PadTruth t;
  if (!scene.pad) return t;
  const PadPlacement& pad = *scene.pad;
  t.pad_present = true;
  t.radius_m = pad.radius_m;
  const double r = pad.radius_m;
  t.T_cam_pad = T_world_cam.inverse() * pad.T_world_pad;
  const Eigen::Matrix3d R = t.T_cam_pad.linear();
  const Eigen::Vector3d c = t.T_cam_pad.translation();
  t.center_cam_m = c;
  t.normal_cam = R.col(2);
  t.distance_m = c.norm();
  t.yaw_deg = pad_yaw_deg(R, forward_in_cam(id));
  // Line of sight from the pad toward the camera is -c.
  t.viewing_angle_deg =
      rad2deg(std::acos(std::clamp(t.normal_cam.dot(-c) / t.distance_m, -1.0, 1.0)));
  t.facing = t.normal_cam.dot(-c) > 0;

  // Circle points c + r (cos phi e1 + sin phi e2): min z = c.z - r * |(e1.z, e2.z)|.
  t.in_front = c.z() - r * std::hypot(R(2, 0), R(2, 1)) > 1e-9;

  // Conic of the outer circle in the undistorted K image.
  Eigen::Matrix3d H;
  H << R.col(0), R.col(1), c;
  H = cam.K() * H;
  const Eigen::Matrix3d Hinv = H.inverse();
  const Eigen::Matrix3d C_pad = Eigen::Vector3d(1, 1, -r * r).asDiagonal();
  Eigen::Matrix3d C = Hinv.transpose() * C_pad * Hinv;
  C = 0.5 * (C + C.transpose());
  C /= C.norm();
  t.conic = C;
  if (t.in_front) {
    if (auto e = ellipse_from_conic(C)) {
      t.ellipse_valid = true;
      t.ellipse = *e;
      t.minor_px = e->b;
    }
  }

  // Visibility: sample the circle; project with distortion; cast rays for occlusion.
  // Largest undistorted radius inside the image (at the corners for barrel distortion; the max
  // over the border in general) guards against the distortion polynomial folding back.
  double r_max = 0;
  const int W = cam.width, Hh = cam.height;
  for (int i = 0; i <= 16; ++i) {
    const double u = (W - 1) * i / 16.0, v = (Hh - 1) * i / 16.0;
    for (const Eigen::Vector2d& px : {Eigen::Vector2d(u, 0), Eigen::Vector2d(u, Hh - 1),
                                      Eigen::Vector2d(0, v), Eigen::Vector2d(W - 1, v)}) {
      r_max = std::max(r_max, cam.pixel_to_normalized(px).norm());
    }
  }
  t.in_image = t.in_front;
  const Eigen::Vector3d o_world = T_world_cam.translation();
  for (int k = 0; k < circle_samples; ++k) {
    const double phi = 2.0 * kPi * k / circle_samples;
    const Eigen::Vector3d p_pad(r * std::cos(phi), r * std::sin(phi), 0.0);
    const Eigen::Vector3d p_cam = t.T_cam_pad * p_pad;
    if (t.in_image) {
      if (p_cam.z() <= 0) {
        t.in_image = false;
      } else {
        const Eigen::Vector2d xn(p_cam.x() / p_cam.z(), p_cam.y() / p_cam.z());
        if (xn.norm() > r_max * 1.001) {
          t.in_image = false;
        } else {
          const Eigen::Vector2d px = cam.normalized_to_pixel(xn);
          if (px.x() < 0 || px.y() < 0 || px.x() > W - 1 || px.y() > Hh - 1) t.in_image = false;
        }
      }
    }
    const Eigen::Vector3d p_world = pad.T_world_pad * p_pad;
    const Eigen::Vector3d ray = p_world - o_world;
    const double dist = ray.norm();
    const auto hit = intersect_scene(scene, o_world, ray / dist);
    if (!hit || hit->t < dist - 1e-4) t.occluded = true;
  }
  t.visible = t.pad_present && t.in_front && t.facing && t.in_image && !t.occluded;
  return t;
}

nlohmann::json to_json(const PadTruth& t) {
  nlohmann::json j;
  j["pad_present"] = t.pad_present;
  j["radius_m"] = t.radius_m;
  std::vector<double> R9, C9;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      R9.push_back(t.T_cam_pad.linear()(i, k));
      C9.push_back(t.conic(i, k));
    }
  }
  auto vec = [](const Eigen::Vector3d& v) { return std::vector<double>{v.x(), v.y(), v.z()}; };
  j["R_cam_pad"] = R9;
  j["t_cam_pad_m"] = vec(t.T_cam_pad.translation());
  j["center_cam_m"] = vec(t.center_cam_m);
  j["normal_cam"] = vec(t.normal_cam);
  j["distance_m"] = t.distance_m;
  j["yaw_deg"] = t.yaw_deg;
  j["viewing_angle_deg"] = t.viewing_angle_deg;
  j["ellipse_valid"] = t.ellipse_valid;
  j["ellipse"] = {{"cx", t.ellipse.cx},
                  {"cy", t.ellipse.cy},
                  {"a", t.ellipse.a},
                  {"b", t.ellipse.b},
                  {"theta_deg", t.ellipse.theta_deg}};
  j["conic"] = C9;
  j["minor_px"] = t.minor_px;
  j["in_front"] = t.in_front;
  j["facing"] = t.facing;
  j["in_image"] = t.in_image;
  j["occluded"] = t.occluded;
  j["visible"] = t.visible;
  return j;
}

}  // namespace alight::render
