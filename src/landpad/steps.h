#pragma once
// The matcher's building blocks, exposed for unit tests (implementation-only header).

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

namespace alight::landpad_steps {

/// Otsu's threshold of grey values in [0, 255] (256-bin histogram): values <= threshold form
/// the dark class. Invalid if all values fall into one bin.
struct OtsuResult {
  bool valid = false;
  double threshold = 0.0;
  double mean_dark = 0.0;
  double mean_bright = 0.0;
};
OtsuResult otsu_threshold(const std::vector<float>& values);
/// The same for the values base[idx[k]] (no copy of them).
OtsuResult otsu_threshold(const float* base, std::span<const int> idx);

/// Normalised cross-correlation of two equally long sequences, in [-1, 1]; 0 if either is
/// constant (no structure to correlate).
double normalized_cross_correlation(const float* a, const float* b, std::size_t n);

/// A line direction vote: angle in degrees (taken modulo 180) and a weight (e.g. the gradient
/// magnitude; 1 for the paper's line count).
struct LineVote {
  double angle_deg = 0.0;
  double weight = 1.0;
};

/// The paper's dominant orientation: a histogram of `bins` bins over [0, 180) (18 bins of 10 deg),
/// the winning bin, alpha = the (weighted) arithmetic mean of the angles in it. With
/// `refine_iterations` > 0 the mean is recomputed over the window of one bin width centred on
/// the previous estimate (taken circularly modulo 180), which removes the bias when the true
/// angle lies near a bin edge and the votes split between two bins. Result in [0, 180), nothing
/// without votes or with bins outside [1, 180].
std::optional<double> dominant_line_angle_deg(const std::vector<LineVote>& votes, int bins = 18,
                                              int refine_iterations = 0);

}  // namespace alight::landpad_steps
