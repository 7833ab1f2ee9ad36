#pragma once
// Small statistics shared by the modules.

#include <algorithm>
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

}  // namespace alight
