#pragma once
// Step 1 of the paper's pipeline: lens undistortion and aspect-ratio correction.
//
// The rectified ("ideal") camera has square pixels: K_rect = [f 0 cx; 0 f cy] with f = fx of the
// calibration, same principal point, no distortion. Two ways are offered:
//  - whole-image remap with precomputed maps (what the paper does), and
//  - a per-pixel look-up table from distorted integer pixels to rectified coordinates, so that
//    only edge points need undistorting (measured faster at equal accuracy; see bench detect).

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "alight/camera/camera_model.h"

namespace alight {

class Rectifier {
 public:
  explicit Rectifier(const CameraInfo& cam);

  const CameraInfo& camera() const { return cam_; }
  /// The rectified camera (square pixels, no distortion), same image size.
  const CameraInfo& rectified_camera() const { return rect_; }

  /// Whole-image rectification (bilinear remap with precomputed fixed-point maps).
  void rectify_image(const cv::Mat& raw, cv::Mat& rectified) const;

  /// Distorted pixel (integer position) -> rectified pixel, from the precomputed table.
  Eigen::Vector2f rectify_pixel(int u, int v) const {
    const float* p = lut_.ptr<float>(v) + 2 * u;
    return {p[0], p[1]};
  }
  /// The table behind rectify_pixel: CV_32FC2, raw integer pixel -> rectified pixel.
  const cv::Mat& point_map() const { return lut_; }
  /// Distorted pixel (sub-pixel) -> rectified pixel, computed exactly (iterative undistortion).
  Eigen::Vector2d rectify_point(const Eigen::Vector2d& raw_px) const;
  /// Rectified pixel -> distorted raw pixel (forward distortion model). Inline (the matcher
  /// calls it thousands of times per candidate); same arithmetic as
  /// cam_.normalized_to_pixel((rect_px - c_rect) / f_rect).
  Eigen::Vector2d unrectify_point(const Eigen::Vector2d& rect_px) const {
    const double x = (rect_px.x() - rect_.cx) / rect_.fx, y = (rect_px.y() - rect_.cy) / rect_.fy;
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (k1_ + r2 * (k2_ + r2 * k3_));
    const double xd = x * radial + 2.0 * p1_ * x * y + p2_ * (r2 + 2.0 * x * x);
    const double yd = y * radial + p1_ * (r2 + 2.0 * y * y) + 2.0 * p2_ * x * y;
    return {cam_.fx * xd + cam_.cx, cam_.fy * yd + cam_.cy};
  }

  /// Maps a conic from rectified pixels to pixels of the calibration's own (undistorted) camera
  /// matrix K: C_K = A^-T C_rect A^-1 with A the affine map rect -> K.
  Eigen::Matrix3d conic_rect_to_calibrated(const Eigen::Matrix3d& C_rect) const;

 private:
  CameraInfo cam_;
  CameraInfo rect_;
  cv::Mat map1_, map2_;  ///< rectified -> raw, fixed point, for cv::remap
  cv::Mat lut_;          ///< CV_32FC2, raw integer pixel -> rectified pixel
  double k1_, k2_, p1_, p2_, k3_;  ///< plumb_bob coefficients of cam_ (for unrectify_point)
};

}  // namespace alight
