#include "alight/render/degrade.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

namespace alight::render {
namespace {

cv::Mat step_image() {
  cv::Mat img(64, 64, CV_8UC1, cv::Scalar(40));
  img(cv::Rect(32, 0, 32, 64)).setTo(200);
  return img;
}

TEST(Degrade, NoiseIsDeterministicPerSeedWithTheRightSigma) {
  cv::Mat flat(200, 200, CV_8UC1, cv::Scalar(128)), a = flat.clone(), b = flat.clone(),
                                                    c = flat.clone();
  add_gaussian_noise(a, 5.0, 7);
  add_gaussian_noise(b, 5.0, 7);
  add_gaussian_noise(c, 5.0, 8);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 0.0);
  cv::Scalar mean, sd;
  cv::meanStdDev(a, mean, sd);
  EXPECT_NEAR(mean[0], 128.0, 0.5);
  EXPECT_NEAR(sd[0], 5.0, 0.3);
}

TEST(Degrade, MotionBlurSpreadsAnEdgeOnlyAlongItsDirection) {
  const cv::Mat img = step_image();
  cv::Mat h, v;
  motion_blur(img, h, 9.0, 0.0);              // along x: across the vertical edge
  motion_blur(img, v, 9.0, 90.0);             // along y: parallel to the edge
  EXPECT_GT(h.at<std::uint8_t>(32, 29), 60);  // blurred across
  EXPECT_LT(h.at<std::uint8_t>(32, 25), 45);  // but only by about half the length
  EXPECT_EQ(cv::norm(v(cv::Rect(0, 8, 64, 48)), img(cv::Rect(0, 8, 64, 48)), cv::NORM_INF), 0.0);
  EXPECT_NEAR(cv::mean(h)[0], cv::mean(img)[0], 0.5);  // energy preserved
}

TEST(Degrade, ExposureAndJpeg) {
  cv::Mat img = step_image();
  adjust_exposure(img, 1.2, 1.0);
  EXPECT_EQ(img.at<std::uint8_t>(0, 0), 48);
  EXPECT_EQ(img.at<std::uint8_t>(0, 63), 240);
  cv::Mat g = step_image();
  adjust_exposure(g, 1.0, 2.0);
  EXPECT_NEAR(g.at<std::uint8_t>(0, 0), 255.0 * std::sqrt(40.0 / 255.0), 1.0);
  cv::Mat noisy(64, 64, CV_8UC1, cv::Scalar(128)), j10, j95;
  add_gaussian_noise(noisy, 20, 3);
  jpeg_roundtrip(noisy, j10, 10);
  jpeg_roundtrip(noisy, j95, 95);
  ASSERT_EQ(j10.type(), CV_8UC1);
  EXPECT_GT(cv::norm(noisy, j10, cv::NORM_L2), 2.0 * cv::norm(noisy, j95, cv::NORM_L2));
  Degradation d;
  d.blur_length_px = 5;
  d.noise_sigma = 3;
  d.jpeg_quality = 70;
  d.gain = 0.9;
  ASSERT_TRUE(d.validate().empty());
  cv::Mat o1, o2;
  degrade(step_image(), o1, d);
  degrade(step_image(), o2, d);
  EXPECT_EQ(cv::norm(o1, o2, cv::NORM_INF), 0.0);
  d.gamma = 0;
  EXPECT_FALSE(d.validate().empty());
}

TEST(Degrade, UnevenLightFallsOffAcrossTheFrameAndDarkensOneSideOfTheShadowsEdge) {
  const cv::Mat flat(100, 200, CV_8UC1, cv::Scalar(200));
  cv::Mat img = flat.clone();
  apply_uneven_light(img, UnevenLight{});
  EXPECT_EQ(cv::norm(img, flat, cv::NORM_INF), 0.0);  // no light change: a copy

  UnevenLight g;
  g.gradient = 0.5;  // along +x: 1 at the left edge, 0.5 at the right
  img = flat.clone();
  apply_uneven_light(img, g);
  EXPECT_NEAR(img.at<std::uint8_t>(50, 0), 200, 1);
  EXPECT_NEAR(img.at<std::uint8_t>(50, 199), 100, 1);
  EXPECT_NEAR(img.at<std::uint8_t>(50, 100), 150, 1.5);
  EXPECT_EQ(img.at<std::uint8_t>(0, 150), img.at<std::uint8_t>(99, 150));  // constant across it

  UnevenLight s;
  s.shadow_factor = 0.4;
  s.shadow_x_px = 100;
  s.shadow_y_px = 50;
  s.shadow_angle_deg = 0.0;  // the line along +x: its left (image up, y < 50) is in shadow
  s.shadow_softness_px = 2.0;
  img = flat.clone();
  apply_uneven_light(img, s);
  EXPECT_NEAR(img.at<std::uint8_t>(10, 100), 80, 1);    // in the shadow
  EXPECT_NEAR(img.at<std::uint8_t>(90, 100), 200, 1);   // in the light
  EXPECT_NEAR(img.at<std::uint8_t>(50, 30), 140, 1.5);  // on the edge: half way

  Degradation d;
  d.light = s;
  d.light.shadow_factor = 1.5;
  EXPECT_FALSE(d.validate().empty());
}

}  // namespace
}  // namespace alight::render
