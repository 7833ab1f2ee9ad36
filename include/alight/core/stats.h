#pragma once
// Small statistics shared by the modules.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace alight {

/// The upper median (element size/2 of the sorted values); 0 for an empty vector.
inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

/// The arithmetic mean; 0 for an empty vector.
inline double mean(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m += x;
  return v.empty() ? 0.0 : m / static_cast<double>(v.size());
}

/// The sample standard deviation (n - 1); 0 for fewer than two values.
inline double sample_std(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = mean(v);
  double s2 = 0.0;
  for (double x : v) s2 += (x - m) * (x - m);
  return std::sqrt(s2 / static_cast<double>(v.size() - 1));
}

/// The q-quantile as the ceil(q n)-th smallest value (nearest rank; q = 0.95: the 95th
/// percentile as the evaluations report it); 0 for an empty vector.
inline double nearest_rank_quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(std::clamp<std::size_t>(k, 1, v.size()) - 1);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace alight
