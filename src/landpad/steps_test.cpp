#include "steps.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace alight::landpad_steps {
namespace {

TEST(Otsu, SplitsTwoModes) {
  std::mt19937 rng(1);
  std::normal_distribution<float> dark(40.0f, 6.0f), bright(200.0f, 8.0f);
  std::vector<float> v;
  for (int i = 0; i < 300; ++i) v.push_back(dark(rng));
  for (int i = 0; i < 700; ++i) v.push_back(bright(rng));
  const OtsuResult r = otsu_threshold(v);
  ASSERT_TRUE(r.valid);
  EXPECT_GT(r.threshold, 70.0);
  EXPECT_LT(r.threshold, 170.0);
  EXPECT_NEAR(r.mean_dark, 40.0, 2.0);
  EXPECT_NEAR(r.mean_bright, 200.0, 2.0);
  int dark_count = 0;
  for (const float x : v) dark_count += x <= r.threshold ? 1 : 0;
  EXPECT_EQ(dark_count, 300);
}

TEST(Otsu, ExactTwoValues) {
  std::vector<float> v(10, 10.0f);
  v.resize(30, 250.0f);
  const OtsuResult r = otsu_threshold(v);
  ASSERT_TRUE(r.valid);
  EXPECT_GE(r.threshold, 10.0);
  EXPECT_LT(r.threshold, 250.0);
  EXPECT_DOUBLE_EQ(r.mean_dark, 10.0);
  EXPECT_DOUBLE_EQ(r.mean_bright, 250.0);
}

TEST(Otsu, ConstantAndEmptyAreInvalid) {
  EXPECT_FALSE(otsu_threshold(std::vector<float>(50, 128.0f)).valid);
  EXPECT_FALSE(otsu_threshold({}).valid);
}

TEST(Otsu, IndexedValuesGiveTheSameResult) {
  // The indexed form (values base[idx[k]], no copy) must agree exactly with the vector form,
  // including values outside [0, 255] and a count that is no multiple of 4.
  std::mt19937 rng(7);
  std::normal_distribution<float> dark(30.0f, 20.0f), bright(190.0f, 40.0f);
  std::vector<float> base(1000);
  for (size_t i = 0; i < base.size(); ++i) base[i] = i % 3 == 0 ? dark(rng) : bright(rng);
  std::vector<int> idx;
  std::vector<float> picked;
  for (int i = 0; i < 999; i += 1 + i % 4) {
    idx.push_back(i);
    picked.push_back(base[i]);
  }
  ASSERT_NE(idx.size() % 4, 0u);
  const OtsuResult a = otsu_threshold(picked), b = otsu_threshold(base.data(), idx);
  ASSERT_TRUE(a.valid);
  EXPECT_EQ(a.valid, b.valid);
  EXPECT_EQ(a.threshold, b.threshold);
  EXPECT_EQ(a.mean_dark, b.mean_dark);
  EXPECT_EQ(a.mean_bright, b.mean_bright);
  EXPECT_FALSE(otsu_threshold(base.data(), std::span<const int>()).valid);
}

TEST(Ncc, KnownValues) {
  const std::vector<float> a{1, 2, 3, 4, 5, 6};
  std::vector<float> b, neg, ortho{1, -1, 1, -1, 1, -1};
  for (const float x : a) {
    b.push_back(3.0f * x - 7.0f);  // affine copies correlate perfectly
    neg.push_back(-x);
  }
  EXPECT_NEAR(normalized_cross_correlation(a.data(), a.data(), a.size()), 1.0, 1e-12);
  EXPECT_NEAR(normalized_cross_correlation(a.data(), b.data(), a.size()), 1.0, 1e-12);
  EXPECT_NEAR(normalized_cross_correlation(a.data(), neg.data(), a.size()), -1.0, 1e-12);
  const std::vector<float> c(6, 4.0f);
  EXPECT_EQ(normalized_cross_correlation(a.data(), c.data(), a.size()), 0.0);
  EXPECT_EQ(normalized_cross_correlation(a.data(), a.data(), 0), 0.0);
  // Hand-computed: a centred = (-2.5 .. 2.5), ortho centred = itself; sum = -3, norms
  // sqrt(17.5) and sqrt(6): -3 / sqrt(105).
  EXPECT_NEAR(normalized_cross_correlation(a.data(), ortho.data(), a.size()),
              -3.0 / std::sqrt(105.0), 1e-9);
}

TEST(DominantLine, MeanOfTheWinningBin) {
  // Three votes in [30, 40), two in [100, 110): the winning bin's arithmetic mean.
  const std::vector<LineVote> v{{31, 1}, {35, 1}, {39, 1}, {101, 1}, {102, 1}};
  EXPECT_NEAR(*dominant_line_angle_deg(v), 35.0, 1e-12);
  // Weights change the winner and the mean.
  const std::vector<LineVote> w{{31, 1}, {35, 1}, {39, 1}, {101, 5}, {104, 1}};
  EXPECT_NEAR(*dominant_line_angle_deg(w), (101.0 * 5 + 104.0) / 6.0, 1e-12);
  // Angles are taken modulo 180.
  const std::vector<LineVote> m{{215, 1}, {-145, 1}, {35, 1}};
  EXPECT_NEAR(*dominant_line_angle_deg(m), 35.0, 1e-12);
  EXPECT_FALSE(dominant_line_angle_deg({}).has_value());
}

TEST(DominantLine, RefinementRemovesBinEdgeBias) {
  // Votes spread evenly around 60 deg, exactly on a bin edge: the paper's mean of one bin is
  // biased by ~2.5 deg, the refined mean is not.
  std::vector<LineVote> v;
  for (int i = -20; i <= 20; ++i) v.push_back({60.0 + 0.2 * i + 0.01, 1.0});
  const double paper = *dominant_line_angle_deg(v, 18, 0);
  const double refined = *dominant_line_angle_deg(v, 18, 2);
  EXPECT_GT(std::abs(paper - 60.0), 1.5);
  EXPECT_NEAR(refined, 60.0, 0.1);
  // Around 0 / 180 the refinement works circularly.
  std::vector<LineVote> z;
  for (int i = -20; i <= 20; ++i) z.push_back({0.2 * i + 0.01, 1.0});
  const double r0 = *dominant_line_angle_deg(z, 18, 2);
  EXPECT_LT(std::min(std::abs(r0), std::abs(180.0 - r0)), 0.1);
}

}  // namespace
}  // namespace alight::landpad_steps
