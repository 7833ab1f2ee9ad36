// The scale estimator on synthetic displacement pairs (with outliers and sonar jumps) and the
// navdata dead reckoning's ground-change detection.
#include <gtest/gtest.h>

#include <random>

#include "alight/core/rotation.h"
#include "alight/slam/navdata_odometry.h"
#include "alight/slam/scale_estimator.h"

namespace alight::slam {
namespace {

struct Synthetic {
  std::vector<ScalePair> pairs;
};

/// Pairs as a flight produces them: visual displacements in map units, metric ones = lambda x
/// visual with sonar noise (vertical), flow noise + a per-run scale error (horizontal).
Synthetic make_pairs(double lambda, int n, double outlier_share, double horizontal_scale_error, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0, 1);
  std::uniform_real_distribution<double> u01(0, 1);
  Synthetic s;
  for (int i = 0; i < n; ++i) {
    ScalePair p;
    const Eigen::Vector3d true_m(0.3 * n01(rng), 0.3 * n01(rng), 0.25 * n01(rng));
    p.visual = true_m / lambda + 0.003 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    p.metric = true_m;
    p.metric.head<2>() *= 1.0 + horizontal_scale_error;
    p.metric.head<2>() += 0.01 * Eigen::Vector2d(n01(rng), n01(rng));
    p.metric.z() += 0.011 * n01(rng);
    if (u01(rng) < outlier_share) p.metric += Eigen::Vector3d(0.5 * n01(rng), 0.5 * n01(rng), 0.4 + 0.3 * u01(rng));
    s.pairs.push_back(p);
  }
  return s;
}

TEST(ScaleEstimator, ClosedFormIsExactWithoutNoise) {
  std::vector<ScalePair> pairs(3);
  pairs[0].visual = {0.1, 0.0, 0.2};
  pairs[1].visual = {0.0, -0.3, 0.1};
  pairs[2].visual = {0.2, 0.1, -0.4};
  for (auto& p : pairs) p.metric = 1.7 * p.visual;
  EXPECT_NEAR(ScaleEstimator::closed_form(pairs, {true, true, true}, ScaleParams{}), 1.7, 1e-9);
}

TEST(ScaleEstimator, RecoversScaleDespiteOutliers) {
  const double lambda = 2.5;
  const Synthetic s = make_pairs(lambda, 120, 0.2, 0.0, 7);
  ScaleEstimator est;
  for (const auto& p : s.pairs) est.add(p);
  ASSERT_TRUE(est.valid());
  EXPECT_NEAR(est.scale() / lambda, 1.0, 0.01) << "rejected " << est.rejected();
  EXPECT_GE(est.rejected(), 15);  // most of the ~24 outliers
  EXPECT_LT(est.rel_std(), 0.02);
  // Without the rejection the same pairs give a biased scale: the test can fail.
  std::vector<bool> all(s.pairs.size(), true);
  const double naive = ScaleEstimator::closed_form(s.pairs, all, ScaleParams{});
  EXPECT_GT(std::abs(naive / lambda - 1.0), 0.05);
}

TEST(ScaleEstimator, HorizontalFlowScaleErrorIsDownWeighted) {
  // A 3 % flow scale error: with the default weighting the estimate stays within 1 %.
  const double lambda = 0.8;
  const Synthetic s = make_pairs(lambda, 80, 0.0, 0.03, 3);
  ScaleEstimator est;
  for (const auto& p : s.pairs) est.add(p);
  EXPECT_NEAR(est.scale() / lambda, 1.0, 0.01);
  ScaleParams equal;
  equal.horizontal_weight = 1.0;
  ScaleEstimator naive(equal);
  for (const auto& p : s.pairs) naive.add(p);
  EXPECT_GT(naive.scale() / lambda - 1.0, 0.012);  // pulled toward the flow's +3 %
}

// GIVEN navdata pairs whose flow-based horizontal side reads 6 % long and a few landpad pairs
// (every axis a few mm) WHEN estimating THEN the landpad pairs set the scale; without them the
// flow's error shows (the test can fail).
TEST(ScaleEstimator, LandpadPairsOutweighTheFlow) {
  const double lambda = 0.22;
  std::mt19937 rng(11);
  std::normal_distribution<double> n01(0, 1);
  ScaleEstimator navdata_only, with_landpad;
  for (int i = 0; i < 60; ++i) {
    ScalePair p;
    const Eigen::Vector3d true_m(0.25 * n01(rng), 0.25 * n01(rng), 0.02 * n01(rng));  // little climbing
    p.visual = true_m / lambda;
    p.metric = true_m;
    p.metric.head<2>() *= 1.06;
    p.metric.z() += 0.006 * n01(rng);
    navdata_only.add(p);
    with_landpad.add(p);
  }
  for (int i = 0; i < 8; ++i) {
    ScalePair p;
    const Eigen::Vector3d true_m(0.08 * n01(rng), 0.02 * n01(rng), 0.15 * n01(rng));  // camera axes
    p.visual = true_m / lambda;
    p.metric = true_m + 0.003 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    p.from_landpad = true;
    with_landpad.add(p);
  }
  ASSERT_TRUE(navdata_only.valid() && with_landpad.valid());
  EXPECT_GT(navdata_only.scale() / lambda - 1.0, 0.03);
  EXPECT_NEAR(with_landpad.scale() / lambda, 1.0, 0.015);
  EXPECT_EQ(with_landpad.landpad_inliers(), 8);
  EXPECT_EQ(navdata_only.landpad_inliers(), 0);
}

TEST(ScaleEstimator, PairsAcrossASonarJumpLeaveTheVerticalOut) {
  const double lambda = 1.3;
  ScaleEstimator est;
  std::mt19937 rng(5);
  std::normal_distribution<double> n01(0, 1);
  for (int i = 0; i < 40; ++i) {
    ScalePair p;
    p.visual = Eigen::Vector3d(0.2 * n01(rng), 0.2 * n01(rng), 0.2 * n01(rng));
    p.metric = lambda * p.visual;
    if (i % 3 == 0) {
      p.metric.z() += 0.14;  // flew over the box: the sonar range dropped by its height
      p.vertical_valid = false;
    }
    est.add(p);
  }
  EXPECT_NEAR(est.scale() / lambda, 1.0, 1e-6);
  EXPECT_EQ(est.rejected(), 0);
}

TEST(NavdataOdometry, SonarStepOverTheBoxKeepsTheHeight) {
  NavdataOdometry odo;
  NavdataMessage m;
  m.flight_state = FlightState::kHovering;
  m.altitude_m = 1.0;
  for (int i = 0; i <= 400; ++i) {  // 2 s at 200 Hz, flying forward at 0.5 m/s at 1 m
    m.t_capture_ns = ms_to_ns(5.0 * i);
    m.velocity_body_mps = {0.5, 0.0, 0.0};
    m.sonar_altitude_m.reset();
    if (i % 8 == 0) m.sonar_altitude_m = i > 200 ? 0.86 : 1.0;  // box (0.14 m) below from 1 s on
    odo.add(m);
  }
  EXPECT_EQ(odo.latest().ground_jumps, 1);
  EXPECT_NEAR(odo.latest().p_odom_m.z(), 1.0, 1e-9);
  EXPECT_NEAR(odo.latest().p_odom_m.x(), 1.0, 0.01);
  // A genuine climb at the same rate as the range change is not a jump.
  NavdataOdometry climb;
  for (int i = 0; i <= 200; ++i) {
    m.t_capture_ns = ms_to_ns(5.0 * i);
    m.velocity_body_mps = {0.0, 0.0, 0.5};
    m.sonar_altitude_m.reset();
    if (i % 8 == 0) m.sonar_altitude_m = 1.0 + 0.5 * 0.005 * i;
    climb.add(m);
  }
  EXPECT_EQ(climb.latest().ground_jumps, 0);
  EXPECT_NEAR(climb.latest().p_odom_m.z(), 1.5, 1e-6);
}

TEST(NavdataOdometry, SmoothedAttitudeAveragesTheNoiseOfASteadyTurn) {
  // GIVEN 2 s at 200 Hz of a steady turn (yaw 20 deg/s, pitch 5 deg/s) with 0.15 deg of white
  // noise on every angle, as the simulator's navdata has
  NavdataOdometry odo;
  NavdataMessage m;
  m.flight_state = FlightState::kHovering;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, deg2rad(0.15));
  const auto truth = [](double t) { return EulerRpy{0.01, deg2rad(5.0) * t, deg2rad(20.0) * t}; };
  for (int i = 0; i <= 400; ++i) {
    const double t = 0.005 * i;
    m.t_capture_ns = s_to_ns(t);
    const EulerRpy a = truth(t);
    m.attitude_rad = {a.roll + noise(rng), a.pitch + noise(rng), a.yaw + noise(rng)};
    odo.add(m);
  }
  // WHEN the attitude is read at 20 times, interpolated and averaged over +- 40 ms
  double sq_at = 0, sq_smoothed = 0;
  for (int k = 0; k < 20; ++k) {
    const TimeNs t = ms_to_ns(300.0 + 70.0 * k + 2.5);
    const EulerRpy want = truth(ns_to_s(t));
    const auto at = odo.at(t);
    const auto smoothed = odo.smoothed_attitude(t, 0.04);
    ASSERT_TRUE(at && smoothed);
    // (yaw relative to the first sample, which had its own noise: compare pitch and roll)
    sq_at += std::pow(at->attitude_rad.pitch - want.pitch, 2) + std::pow(at->attitude_rad.roll - want.roll, 2);
    sq_smoothed += std::pow(smoothed->pitch - want.pitch, 2) + std::pow(smoothed->roll - want.roll, 2);
  }
  // THEN the average is unbiased by the turn and its noise about sqrt(17) times smaller
  EXPECT_LT(rad2deg(std::sqrt(sq_smoothed / 40)), 0.06);
  EXPECT_LT(std::sqrt(sq_smoothed), 0.5 * std::sqrt(sq_at));
  // AND without samples on both sides it falls back to the interpolated attitude
  const auto end = odo.smoothed_attitude(s_to_ns(2.0), 0.04);
  ASSERT_TRUE(end);
  EXPECT_DOUBLE_EQ(end->pitch, odo.at(s_to_ns(2.0))->attitude_rad.pitch);
}

TEST(ScaleEstimator, RecencyWeightFollowsADriftingMapScale) {
  // GIVEN 10 s of pairs (every 0.5 s) of a map at 2.0 m/unit, then 4 s at 2.3 m/unit (the map's
  // scale drifted as it grew)
  std::vector<ScalePair> pairs;
  std::mt19937 rng(5);
  std::normal_distribution<double> n01(0, 1);
  for (int i = 0; i < 28; ++i) {
    ScalePair p;
    p.t0_ns = s_to_ns(0.5 * i);
    p.t1_ns = s_to_ns(0.5 * (i + 1));
    const double lambda = i < 20 ? 2.0 : 2.3;
    p.metric = Eigen::Vector3d(0.2 * n01(rng), 0.2 * n01(rng), 0.1 + 0.05 * n01(rng));
    p.visual = p.metric / lambda;
    p.metric.z() += 0.004 * n01(rng);
    pairs.push_back(p);
  }
  ScaleParams recent;
  recent.recency_tau_s = 1.5;
  ScaleParams whole = recent;
  whole.recency_tau_s = 0.0;
  ScaleEstimator a(recent), b(whole);
  for (const auto& p : pairs) {
    a.add(p);
    b.add(p);
  }
  // THEN with the recency weight the estimate is the recent scale; one scale for all pairs
  // stays near the old one (the new pairs are rejected as outliers or outweighed)
  ASSERT_TRUE(a.valid() && b.valid());
  EXPECT_NEAR(a.scale(), 2.3, 0.03);
  EXPECT_LT(b.scale(), 2.15);
  EXPECT_LT(a.pairs(), 28);  // pairs older than ~10 tau were dropped
  EXPECT_LT(a.rel_std(), 0.05);
}

}  // namespace
}  // namespace alight::slam
