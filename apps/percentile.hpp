#pragma once
// The p-quantile (0..1) of a non-empty sample, by the lower index floor(p (n - 1)): legslam report's map
// extents and legslam frontend's error quantiles.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace legslam::apps {

inline double percentileOf(std::vector<double> v, double p) {
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return v[i];
}

}  // namespace legslam::apps
