#include "alight/ellipse/edges.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

namespace alight {
namespace {

// A noisy picture with edges in every direction: filled and outlined ellipses, lines and boxes
// of random grey levels, blurred, plus Gaussian noise.
cv::Mat test_image(unsigned seed, int w, int h, double noise_sigma) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  cv::Mat img(h, w, CV_8UC1, cv::Scalar(128));
  for (int k = 0; k < 40; ++k) {
    const cv::Scalar grey(255 * u(rng));
    const cv::Point c(int(w * u(rng)), int(h * u(rng)));
    const int thick = u(rng) < 0.5 ? -1 : 1 + int(3 * u(rng));
    switch (k % 3) {
      case 0:
        cv::ellipse(img, c, cv::Size(3 + int(60 * u(rng)), 3 + int(40 * u(rng))), 180 * u(rng), 0,
                    360, grey, thick, cv::LINE_AA);
        break;
      case 1:
        cv::line(img, c, cv::Point(int(w * u(rng)), int(h * u(rng))), grey, 1 + int(3 * u(rng)),
                 cv::LINE_AA);
        break;
      default:
        cv::rectangle(img, cv::Rect(c.x, c.y, 5 + int(50 * u(rng)), 5 + int(50 * u(rng))), grey,
                      thick);
    }
  }
  cv::GaussianBlur(img, img, cv::Size(0, 0), 0.8);
  cv::Mat noise(h, w, CV_16SC1);
  cv::randn(noise, 0, noise_sigma);
  cv::Mat out;
  img.convertTo(out, CV_16SC1);
  out += noise;
  out.convertTo(out, CV_8UC1);
  return out;
}

// A plain reference of the same Canny: L1 magnitude (0 outside the image); the gradient
// direction quantised at 22.5 and 67.5 degrees (tan 22.5 deg in 15-bit fixed point, as the
// detector); a pixel is a candidate if its magnitude is > low, > the neighbour behind it and >=
// the one ahead along the direction, a seed if also > high; edges are the candidates
// 8-connected to a seed. 255 on edges, 0 elsewhere.
cv::Mat reference_canny(const cv::Mat& dx, const cv::Mat& dy, int low, int high) {
  const int H = dx.rows, W = dx.cols;
  auto mag = [&](int x, int y) {
    if (x < 0 || y < 0 || x >= W || y >= H) return 0;
    return std::abs(int(dx.at<int16_t>(y, x))) + std::abs(int(dy.at<int16_t>(y, x)));
  };
  constexpr int kShift = 15;
  const int tg22 = int(std::tan(M_PI / 8) * (1 << kShift) + 0.5);
  cv::Mat cls(H, W, CV_8UC1, cv::Scalar(0));  // 0 none, 1 candidate, 2 seed
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const int gx = dx.at<int16_t>(y, x), gy = dy.at<int16_t>(y, x);
      const int ax = std::abs(gx), ay = std::abs(gy), v = mag(x, y);
      int na, nb;
      if ((ay << kShift) < ax * tg22) {  // horizontal gradient
        na = mag(x - 1, y), nb = mag(x + 1, y);
      } else if ((ay << kShift) > ax * tg22 + (ax << (kShift + 1))) {  // vertical
        na = mag(x, y - 1), nb = mag(x, y + 1);
      } else if ((gx < 0) == (gy < 0)) {  // diagonal along (1, 1)
        na = mag(x - 1, y - 1), nb = mag(x + 1, y + 1);
      } else {  // diagonal along (1, -1)
        na = mag(x + 1, y - 1), nb = mag(x - 1, y + 1);
      }
      if (v > low && v > na && v >= nb) cls.at<uint8_t>(y, x) = v > high ? 2 : 1;
    }
  }
  cv::Mat out(H, W, CV_8UC1, cv::Scalar(0));
  std::vector<cv::Point> todo;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (cls.at<uint8_t>(y, x) == 2) {
        out.at<uint8_t>(y, x) = 255;
        todo.emplace_back(x, y);
      }
  while (!todo.empty()) {
    const cv::Point p = todo.back();
    todo.pop_back();
    for (int oy = -1; oy <= 1; ++oy)
      for (int ox = -1; ox <= 1; ++ox) {
        const cv::Point q(p.x + ox, p.y + oy);
        if (q.x < 0 || q.y < 0 || q.x >= W || q.y >= H) continue;
        if (cls.at<uint8_t>(q) == 1 && out.at<uint8_t>(q) == 0) {
          out.at<uint8_t>(q) = 255;
          todo.push_back(q);
        }
      }
  }
  return out;
}

TEST(CannyPadded, EqualsThePlainReference) {
  std::vector<uint8_t*> stack;
  cv::Mat padded, dx, dy;
  int total = 0;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    // Sizes whose width is and is not a multiple of 8 (the seed scan reads 8 bytes at a time).
    const int w = seed % 2 ? 640 : 203, h = seed % 3 ? 360 : 97;
    const cv::Mat img = test_image(seed, w, h, 1.0 + seed % 4 * 3.0);
    cv::spatialGradient(img, dx, dy, 3, cv::BORDER_REPLICATE);
    const int high = 40 + 20 * int(seed % 5), low = high / 2;
    const int count = canny_padded(dx, dy, low, high, padded, stack);
    const cv::Mat expected = reference_canny(dx, dy, low, high);
    ASSERT_EQ(padded.size(), cv::Size(w + 2, h + 2));
    const cv::Mat inner = padded(cv::Rect(1, 1, w, h));
    EXPECT_EQ(cv::countNonZero(inner != expected), 0) << "seed " << seed;
    EXPECT_EQ(count, cv::countNonZero(expected)) << "seed " << seed;
    total += count;
    // The border stays zero (the contour tracer relies on it), and only 0 and 255 remain.
    cv::Mat ring = padded.clone();
    ring(cv::Rect(1, 1, w, h)).setTo(0);
    EXPECT_EQ(cv::countNonZero(ring), 0);
    EXPECT_EQ(cv::countNonZero(inner == 255) + cv::countNonZero(inner == 0), w * h);
  }
  EXPECT_GT(total, 10000);  // the images do have edges
}

TEST(CannyPadded, EveryPixelStrongAndTinyImages) {
  std::vector<uint8_t*> stack;
  cv::Mat padded;
  // A checkerboard of single pixels: every magnitude is far above both thresholds and the
  // suppression keeps many of them (ties), so the hysteresis stack gets deep.
  cv::Mat img(37, 45, CV_8UC1);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) img.at<uint8_t>(y, x) = (x + y) % 2 ? 255 : 0;
  cv::Mat dx, dy;
  cv::spatialGradient(img, dx, dy, 3, cv::BORDER_REPLICATE);
  const int count = canny_padded(dx, dy, 1, 2, padded, stack);
  const cv::Mat expected = reference_canny(dx, dy, 1, 2);
  EXPECT_EQ(count, cv::countNonZero(expected));
  EXPECT_EQ(cv::countNonZero(padded(cv::Rect(1, 1, img.cols, img.rows)) != expected), 0);
  for (const cv::Size s : {cv::Size(1, 1), cv::Size(2, 5), cv::Size(5, 2)}) {
    const cv::Mat z(s, CV_16SC1, cv::Scalar(100));
    EXPECT_EQ(canny_padded(z, z, 1, 2, padded, stack), 0);
    EXPECT_EQ(padded.size(), cv::Size(s.width + 2, s.height + 2));
    EXPECT_EQ(cv::countNonZero(padded), 0);
  }
}

}  // namespace
}  // namespace alight
