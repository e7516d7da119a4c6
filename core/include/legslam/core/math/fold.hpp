#pragma once
// A fold over many values along four interleaved chains. A min or max over a point cloud's times is one
// chain of instructions each waiting on the last (four cycles apiece); four independent chains keep the unit
// busy and make such a loop about four times faster. Used where whole clouds are walked per scan.
#include <cstddef>

namespace legslam {

/// op folded over value(0), ..., value(n - 1), starting from `start`: each of four chains folds every fourth
/// value, then the chains are folded together. For associative and commutative ops (min, max, and pairs of
/// them) the answer is the sequential fold's; with std::min / std::max and a non-NaN start, NaN values are
/// skipped exactly as the sequential fold skips them.
template <typename T, typename Value, typename Op>
T fold4(size_t n, const T& start, const Value& value, const Op& op) {
  T m[4] = {start, start, start, start};
  size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    for (size_t j = 0; j < 4; ++j) m[j] = op(m[j], value(i + j));
  }
  for (; i < n; ++i) m[0] = op(m[0], value(i));
  return op(op(m[0], m[1]), op(m[2], m[3]));
}

}  // namespace legslam
