#pragma once
// Image degradations for evaluating the detector on rendered frames: uneven light, sensor noise,
// motion blur, exposure, JPEG-like compression. Each is a separate function on 8-bit images (grey
// or BGR) and is deterministic: the same input, parameters and seed give the same output.

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

namespace alight::render {

/// Adds zero-mean Gaussian noise of `sigma` grey levels, from a generator seeded with `seed`.
void add_gaussian_noise(cv::Mat& img, double sigma, std::uint64_t seed);

/// Linear motion blur: the mean of the image shifted along a segment of `length_px` pixels
/// centred on each pixel, in direction `angle_deg` (from image x toward y). length <= 1: a copy.
void motion_blur(const cv::Mat& in, cv::Mat& out, double length_px, double angle_deg);

/// Exposure change: out = 255 * (gain * in / 255)^(1 / gamma), saturated (gamma > 0).
void adjust_exposure(cv::Mat& img, double gain, double gamma);

/// JPEG round trip at `quality` (1..100) through cv::imencode / cv::imdecode.
void jpeg_roundtrip(const cv::Mat& in, cv::Mat& out, int quality);

/// Uneven light on the scene (multiplies the picture): a linear falloff across the frame, to
/// 1 - gradient at the far side in direction gradient_angle_deg (from image x toward y), and a
/// shadow of relative brightness shadow_factor on the side of the line through (shadow_x_px,
/// shadow_y_px) at shadow_angle_deg to its left (image coordinates), its edge a ramp of
/// shadow_softness_px. gradient 0 and shadow_factor 1: a copy.
struct UnevenLight {
  double gradient = 0.0;
  double gradient_angle_deg = 0.0;
  double shadow_factor = 1.0;
  double shadow_x_px = 0.0, shadow_y_px = 0.0, shadow_angle_deg = 0.0;
  double shadow_softness_px = 1.0;
};
void apply_uneven_light(cv::Mat& img, const UnevenLight& l);

/// All of the above in the order a camera sees them: light, blur, exposure, noise, compression.
struct Degradation {
  UnevenLight light;          ///< uneven light on the scene (default: none)
  double blur_length_px = 0;  ///< motion blur length, pixels (0: none)
  double blur_angle_deg = 0;  ///< motion blur direction, from image x toward y
  double gain = 1.0;          ///< exposure gain
  double gamma = 1.0;         ///< exposure gamma
  double noise_sigma = 0;     ///< Gaussian noise, grey levels (0: none)
  int jpeg_quality = 0;       ///< JPEG quality 1..100 (0: none)
  std::uint64_t seed = 1;     ///< noise seed

  std::string validate() const;  ///< error message, empty if valid
};
void degrade(const cv::Mat& in, cv::Mat& out, const Degradation& d);

}  // namespace alight::render
