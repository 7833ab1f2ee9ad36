#include "alight/camera/camera_model.h"

#include <gtest/gtest.h>

#include "alight/camera/mount.h"

namespace alight {
namespace {

TEST(CameraInfo, LoadsShippedCalibrations) {
  auto front = load_camera_info(default_calibration_path(CameraId::kFront));
  ASSERT_TRUE(front.ok()) << front.error();
  EXPECT_EQ(front->width, 640);
  EXPECT_EQ(front->height, 360);
  EXPECT_DOUBLE_EQ(front->fx, 569.883);
  EXPECT_DOUBLE_EQ(front->cy, 135.879);
  EXPECT_DOUBLE_EQ(front->dist[0], -0.526629);
  auto bottom = load_camera_info(default_calibration_path(CameraId::kBottom));
  ASSERT_TRUE(bottom.ok()) << bottom.error();
  EXPECT_DOUBLE_EQ(bottom->fy, 701.654);
}

TEST(CameraInfo, YamlRoundTrip) {
  CameraInfo c;
  c.camera_name = "test";
  c.width = 320;
  c.height = 240;
  c.fx = 300.5;
  c.fy = 301.25;
  c.cx = 160.1;
  c.cy = 119.9;
  c.dist = {0.1, -0.02, 0.001, -0.002, 0.003};
  auto back = parse_camera_info(camera_info_to_yaml(c), "mem");
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->camera_name, "test");
  EXPECT_DOUBLE_EQ(back->fy, c.fy);
  for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(back->dist[i], c.dist[i]);
}

TEST(CameraInfo, BadFilesGiveOneLineErrors) {
  auto missing = load_camera_info("/nonexistent/calib.yaml");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("cannot open"), std::string::npos);

  auto garbage = parse_camera_info("image_width: [1, 2\n", "bad.yaml");
  ASSERT_FALSE(garbage.ok());
  EXPECT_EQ(garbage.error().rfind("bad.yaml:", 0), 0u) << garbage.error();

  auto wrong_k = parse_camera_info(
      "image_width: 640\nimage_height: 360\ncamera_matrix: {rows: 3, cols: 3, data: [1, 2, 3]}\n",
      "k.yaml");
  ASSERT_FALSE(wrong_k.ok());
  EXPECT_NE(wrong_k.error().find("camera_matrix"), std::string::npos);

  auto neg_f = parse_camera_info(
      "image_width: 640\nimage_height: 360\n"
      "camera_matrix: {rows: 3, cols: 3, data: [-5, 0, 3, 0, 5, 3, 0, 0, 1]}\n",
      "f.yaml");
  ASSERT_FALSE(neg_f.ok());
}

TEST(CameraInfo, UndistortInvertsDistortOverTheForwardImage) {
  auto cam = load_camera_info(default_calibration_path(CameraId::kFront));
  ASSERT_TRUE(cam.ok());
  for (int v = 0; v < 360; v += 30) {
    for (int u = 0; u < 640; u += 40) {
      const Eigen::Vector2d px(u, v);
      const Eigen::Vector2d xn = cam->pixel_to_normalized(px);
      const Eigen::Vector2d back = cam->normalized_to_pixel(xn);
      EXPECT_NEAR((back - px).norm(), 0.0, 1e-6) << u << "," << v;
    }
  }
}

TEST(CameraMount, FrontLooksForwardBottomLooksDown) {
  const auto front = ardrone_mount(CameraId::kFront);
  const auto bottom = ardrone_mount(CameraId::kBottom);
  // Optical axis (camera z) in the body frame.
  EXPECT_TRUE(front.T_body_cam.linear().col(2).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(bottom.T_body_cam.linear().col(2).isApprox(-Eigen::Vector3d::UnitZ()));
  // Bottom image "up" (-y) points to the nose; image right (x) is the drone's right (-y body).
  EXPECT_TRUE((-bottom.T_body_cam.linear().col(1)).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(bottom.T_body_cam.linear().col(0).isApprox(-Eigen::Vector3d::UnitY()));
  EXPECT_NEAR(front.T_body_cam.translation().x() - bottom.T_body_cam.translation().x(), 0.257, 1e-12);
  EXPECT_NEAR(front.T_body_cam.linear().determinant(), 1.0, 1e-12);
  EXPECT_NEAR(bottom.T_body_cam.linear().determinant(), 1.0, 1e-12);
}

TEST(CameraMount, AMisalignmentTurnsTheCameraAboutItsOwnAxes) {
  ArdroneMountParams p;
  p.front_misalignment_rad = {0.02, 0.0, 0.0};  // about camera x: the view tilts up
  p.bottom_misalignment_rad = {0.0, 0.0, 0.03};  // about the optical axis: the image rolls
  const auto front = ardrone_mount(CameraId::kFront, p);
  const auto bottom = ardrone_mount(CameraId::kBottom, p);
  const Eigen::Vector3d axis = front.T_body_cam.linear().col(2);
  EXPECT_NEAR(axis.z(), std::sin(0.02), 1e-12);  // camera y is body -z: rotating z toward -y
  EXPECT_NEAR(axis.x(), std::cos(0.02), 1e-12);
  EXPECT_TRUE(bottom.T_body_cam.linear().col(2).isApprox(-Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d right = bottom.T_body_cam.linear().col(0);
  EXPECT_NEAR(std::acos(right.dot(-Eigen::Vector3d::UnitY())), 0.03, 1e-9);
  // The positions do not move.
  const Eigen::Vector3d nominal = ardrone_mount(CameraId::kFront).T_body_cam.translation();
  EXPECT_TRUE(front.T_body_cam.translation().isApprox(nominal));
  EXPECT_NEAR(front.T_body_cam.linear().determinant(), 1.0, 1e-12);
}

}  // namespace
}  // namespace alight
