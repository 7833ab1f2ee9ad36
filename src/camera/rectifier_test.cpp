#include "alight/camera/rectifier.h"

#include <gtest/gtest.h>

#include <Eigen/LU>

namespace alight {
namespace {

TEST(Rectifier, LookupTableMatchesExactUndistortion) {
  auto cam = load_camera_info(default_calibration_path(CameraId::kFront));
  ASSERT_TRUE(cam.ok());
  Rectifier r(*cam);
  EXPECT_DOUBLE_EQ(r.rectified_camera().fx, r.rectified_camera().fy);
  for (int v = 3; v < 360; v += 37) {
    for (int u = 5; u < 640; u += 53) {
      const Eigen::Vector2d exact = r.rectify_point({double(u), double(v)});
      const Eigen::Vector2f lut = r.rectify_pixel(u, v);
      EXPECT_NEAR((exact - lut.cast<double>()).norm(), 0.0, 1e-3);
      EXPECT_NEAR((r.unrectify_point(exact) - Eigen::Vector2d(u, v)).norm(), 0.0, 1e-6);
    }
  }
}

TEST(Rectifier, InlineUnrectifyIsTheCameraModel) {
  // unrectify_point is written out inline for speed; it must stay the camera model's forward
  // distortion of the rectified camera's normalised coordinates, for both calibrations.
  for (const CameraId id : {CameraId::kFront, CameraId::kBottom}) {
    auto cam = load_camera_info(default_calibration_path(id));
    ASSERT_TRUE(cam.ok());
    Rectifier r(*cam);
    const CameraInfo& rc = r.rectified_camera();
    for (double v = -40.0; v < 400.0; v += 23.7) {
      for (double u = -50.0; u < 700.0; u += 31.3) {
        const Eigen::Vector2d model =
            cam->normalized_to_pixel({(u - rc.cx) / rc.fx, (v - rc.cy) / rc.fy});
        EXPECT_NEAR((r.unrectify_point({u, v}) - model).norm(), 0.0, 1e-9) << u << " " << v;
      }
    }
  }
}

TEST(Rectifier, ConicMapsToCalibratedPixels) {
  auto cam = load_camera_info(default_calibration_path(CameraId::kFront));
  ASSERT_TRUE(cam.ok());
  Rectifier r(*cam);
  // A circle of radius 40 around (300, 150) in rectified pixels.
  Eigen::Matrix3d C;
  C << 1, 0, -300, 0, 1, -150, -300, -150, 300.0 * 300 + 150.0 * 150 - 1600;
  const Eigen::Matrix3d CK = r.conic_rect_to_calibrated(C);
  const Eigen::Matrix3d A = cam->K() * r.rectified_camera().K().inverse();
  for (int i = 0; i < 12; ++i) {
    const double a = i * 0.5;
    const Eigen::Vector3d p_rect(300 + 40 * std::cos(a), 150 + 40 * std::sin(a), 1);
    const Eigen::Vector3d p_k = A * p_rect;
    EXPECT_NEAR(p_k.dot(CK * p_k) / CK.norm(), 0.0, 1e-9);
  }
}

TEST(Rectifier, WholeImageRemapAgreesWithPointMap) {
  auto cam = load_camera_info(default_calibration_path(CameraId::kBottom));
  ASSERT_TRUE(cam.ok());
  Rectifier r(*cam);
  // A raw image whose value encodes the column: after remap, the rectified pixel's value must be
  // the raw column it came from.
  cv::Mat raw(cam->height, cam->width, CV_32F);
  for (int v = 0; v < raw.rows; ++v)
    for (int u = 0; u < raw.cols; ++u) raw.at<float>(v, u) = static_cast<float>(u);
  cv::Mat rect;
  r.rectify_image(raw, rect);
  const Eigen::Vector2d src = r.unrectify_point({320.0, 180.0});
  EXPECT_NEAR(rect.at<float>(180, 320), src.x(), 0.05);
}

}  // namespace
}  // namespace alight
