#include "alight/camera/rectifier.h"

#include <Eigen/LU>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace alight {

Rectifier::Rectifier(const CameraInfo& cam)
    : cam_(cam),
      rect_(cam),
      k1_(cam.dist[0]),
      k2_(cam.dist[1]),
      p1_(cam.dist[2]),
      p2_(cam.dist[3]),
      k3_(cam.dist[4]) {
  rect_.camera_name = cam.camera_name + "_rect";
  rect_.fy = cam.fx;  // aspect-ratio correction: square pixels
  rect_.dist = {0, 0, 0, 0, 0};

  cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  cv::Mat Knew = (cv::Mat_<double>(3, 3) << rect_.fx, 0, rect_.cx, 0, rect_.fy, rect_.cy, 0, 0, 1);
  cv::Mat D = (cv::Mat_<double>(1, 5) << cam.dist[0], cam.dist[1], cam.dist[2], cam.dist[3],
               cam.dist[4]);
  cv::initUndistortRectifyMap(K, D, cv::Mat(), Knew, cv::Size(cam.width, cam.height), CV_16SC2,
                              map1_, map2_);

  lut_.create(cam.height, cam.width, CV_32FC2);
  for (int v = 0; v < cam.height; ++v) {
    float* row = lut_.ptr<float>(v);
    for (int u = 0; u < cam.width; ++u) {
      const Eigen::Vector2d r = rectify_point({double(u), double(v)});
      row[2 * u] = static_cast<float>(r.x());
      row[2 * u + 1] = static_cast<float>(r.y());
    }
  }
}

void Rectifier::rectify_image(const cv::Mat& raw, cv::Mat& rectified) const {
  cv::remap(raw, rectified, map1_, map2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
}

Eigen::Vector2d Rectifier::rectify_point(const Eigen::Vector2d& raw_px) const {
  const Eigen::Vector2d xn = cam_.pixel_to_normalized(raw_px);
  return {rect_.fx * xn.x() + rect_.cx, rect_.fy * xn.y() + rect_.cy};
}

Eigen::Matrix3d Rectifier::conic_rect_to_calibrated(const Eigen::Matrix3d& C_rect) const {
  // A maps rectified pixels to calibrated-K pixels: x_K = x_r, y_K = cy + (y_r - cy) fy/f.
  Eigen::Matrix3d A = cam_.K() * rect_.K().inverse();
  const Eigen::Matrix3d Ainv = A.inverse();
  return Ainv.transpose() * C_rect * Ainv;
}

}  // namespace alight
