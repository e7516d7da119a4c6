#pragma once
// The p-quantile (0..1) of a sample, by the lower index floor(p (n - 1)); 0 for an empty one: legslam report's
// map extents, legslam frontend's error quantiles, the timing and latency figures of summary.json.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace legslam::eval {

inline double percentileOf(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return v[i];
}

}  // namespace legslam::eval
