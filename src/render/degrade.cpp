#include "alight/render/degrade.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "alight/core/rotation.h"

namespace alight::render {

void add_gaussian_noise(cv::Mat& img, double sigma, std::uint64_t seed) {
  if (sigma <= 0) return;
  cv::RNG rng(seed == 0 ? 0x2545F4914F6CDD1DULL : seed);
  cv::Mat noise(img.size(), CV_MAKETYPE(CV_32F, img.channels()));
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat f;
  img.convertTo(f, CV_32F);
  f += noise;
  f.convertTo(img, img.type());  // rounds and saturates
}

void motion_blur(const cv::Mat& in, cv::Mat& out, double length_px, double angle_deg) {
  if (length_px <= 1.0) {
    in.copyTo(out);
    return;
  }
  // Kernel: an antialiased line segment of the given length, normalised to sum 1.
  const int half = static_cast<int>(std::ceil(length_px / 2.0)) + 1;
  const int size = 2 * half + 1;
  cv::Mat k = cv::Mat::zeros(size, size, CV_32F);
  const double a = angle_deg * 3.14159265358979323846 / 180.0;
  const int steps = static_cast<int>(std::ceil(length_px * 8));
  for (int i = 0; i <= steps; ++i) {
    const double s = (static_cast<double>(i) / steps - 0.5) * length_px;
    const double x = half + s * std::cos(a), y = half + s * std::sin(a);
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    k.at<float>(y0, x0) += static_cast<float>((1 - fx) * (1 - fy));
    k.at<float>(y0, x0 + 1) += static_cast<float>(fx * (1 - fy));
    k.at<float>(y0 + 1, x0) += static_cast<float>((1 - fx) * fy);
    k.at<float>(y0 + 1, x0 + 1) += static_cast<float>(fx * fy);
  }
  k /= cv::sum(k)[0];
  cv::filter2D(in, out, -1, k, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
}

void adjust_exposure(cv::Mat& img, double gain, double gamma) {
  if (gain == 1.0 && gamma == 1.0) return;
  cv::Mat lut(1, 256, CV_8U);
  for (int i = 0; i < 256; ++i) {
    const double v = std::clamp(gain * i / 255.0, 0.0, 1.0);
    lut.at<std::uint8_t>(i) = cv::saturate_cast<std::uint8_t>(255.0 * std::pow(v, 1.0 / gamma));
  }
  cv::LUT(img, lut, img);
}

void apply_uneven_light(cv::Mat& img, const UnevenLight& l) {
  if (l.gradient == 0.0 && l.shadow_factor == 1.0) return;
  const double ga = l.gradient_angle_deg * kPi / 180.0, sa = l.shadow_angle_deg * kPi / 180.0;
  const double gx = std::cos(ga), gy = std::sin(ga);
  // The gradient runs over the frame's extent along its direction.
  const double w = img.cols - 1.0, h = img.rows - 1.0;
  const double p_min = std::min({0.0, w * gx, h * gy, w * gx + h * gy});
  const double p_max = std::max({0.0, w * gx, h * gy, w * gx + h * gy});
  const double span = std::max(1.0, p_max - p_min);
  // Signed distance to the shadow's line, positive on its left (toward -normal in y-down axes).
  const double nx = std::sin(sa), ny = -std::cos(sa);
  const double soft = std::max(1e-3, l.shadow_softness_px);
  cv::Mat field(img.size(), CV_32F);
  for (int v = 0; v < img.rows; ++v) {
    float* row = field.ptr<float>(v);
    for (int u = 0; u < img.cols; ++u) {
      double f = 1.0 - l.gradient * ((u * gx + v * gy) - p_min) / span;
      const double d = (u - l.shadow_x_px) * nx + (v - l.shadow_y_px) * ny;
      const double in_shadow = std::clamp(0.5 + d / soft, 0.0, 1.0);
      f *= 1.0 - (1.0 - l.shadow_factor) * in_shadow;
      row[u] = static_cast<float>(f);
    }
  }
  cv::Mat lit;
  img.convertTo(lit, CV_32F);
  if (img.channels() == 1) {
    lit = lit.mul(field);
  } else {
    std::vector<cv::Mat> ch;
    cv::split(lit, ch);
    for (auto& c : ch) c = c.mul(field);
    cv::merge(ch, lit);
  }
  lit.convertTo(img, img.type());
}

void jpeg_roundtrip(const cv::Mat& in, cv::Mat& out, int quality) {
  std::vector<std::uint8_t> buf;
  cv::imencode(".jpg", in, buf, {cv::IMWRITE_JPEG_QUALITY, std::clamp(quality, 1, 100)});
  out = cv::imdecode(buf, in.channels() == 1 ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
}

std::string Degradation::validate() const {
  if (blur_length_px < 0 || blur_length_px > 200) return "blur length must be in [0, 200] px";
  if (!(gain > 0)) return "gain must be positive";
  if (!(gamma > 0)) return "gamma must be positive";
  if (noise_sigma < 0) return "noise sigma must be >= 0";
  if (!(light.gradient >= 0 && light.gradient < 1)) return "light gradient must be in [0, 1)";
  if (!(light.shadow_factor > 0 && light.shadow_factor <= 1))
    return "shadow factor must be in (0, 1]";
  if (jpeg_quality < 0 || jpeg_quality > 100)
    return fmt::format("jpeg quality {} not in 0..100", jpeg_quality);
  return {};
}

void degrade(const cv::Mat& in, cv::Mat& out, const Degradation& d) {
  cv::Mat img, lit = in;
  if (d.light.gradient != 0.0 || d.light.shadow_factor != 1.0) {
    lit = in.clone();
    apply_uneven_light(lit, d.light);
  }
  motion_blur(lit, img, d.blur_length_px, d.blur_angle_deg);
  adjust_exposure(img, d.gain, d.gamma);
  add_gaussian_noise(img, d.noise_sigma, d.seed);
  if (d.jpeg_quality > 0) {
    jpeg_roundtrip(img, out, d.jpeg_quality);
  } else {
    out = img;
  }
}

}  // namespace alight::render
