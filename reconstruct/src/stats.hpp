// Medians for the image method (private to reconstruct/).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace rheobed::reconstruct {

// The median of v, reordering it (O(n), nth_element); NaN when empty. The values must be finite.
inline double median_in_place(std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

// The median of the finite values of v (NaN when there are none).
inline double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  return median_in_place(v);
}

}  // namespace rheobed::reconstruct
