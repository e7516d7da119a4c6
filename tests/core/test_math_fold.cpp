// fold4 against the sequential fold it replaces: every length around the four chains' boundaries, NaN values
// anywhere after the start, and a min/max pair as deskew uses it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "legslam/core/math/fold.hpp"

namespace legslam {
namespace {

float sequentialMin(const std::vector<float>& v) {
  float m = v[0];
  for (float x : v) m = std::min(m, x);
  return m;
}

float sequentialMax(const std::vector<float>& v) {
  float m = v[0];
  for (float x : v) m = std::max(m, x);
  return m;
}

TEST(Fold4, MinAndMaxEqualTheSequentialFoldForEveryLength) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-5.f, 5.f);
  const auto min_op = [](float a, float b) { return std::min(a, b); };
  const auto max_op = [](float a, float b) { return std::max(a, b); };
  for (size_t n = 1; n <= 37; ++n) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<float> v(n);
      for (float& x : v) x = u(rng);
      if (trial % 2 == 1 && n > 1) v[1 + rng() % (n - 1)] = std::numeric_limits<float>::quiet_NaN();
      const auto value = [&](size_t i) { return v[i]; };
      EXPECT_EQ(fold4(n, v[0], value, min_op), sequentialMin(v)) << "n " << n;
      EXPECT_EQ(fold4(n, v[0], value, max_op), sequentialMax(v)) << "n " << n;
      using Span = std::pair<float, float>;
      const Span s = fold4(
          n, Span{v[0], v[0]}, [&](size_t i) { return Span{v[i], v[i]}; },
          [](const Span& a, const Span& b) { return Span{std::min(a.first, b.first), std::max(a.second, b.second)}; });
      EXPECT_EQ(s.first, sequentialMin(v));
      EXPECT_EQ(s.second, sequentialMax(v));
    }
  }
}

TEST(Fold4, NoValuesGiveTheStart) {
  const auto value = [](size_t) { return 1.0; };
  EXPECT_EQ(fold4(0, 3.0, value, [](double a, double b) { return std::max(a, b); }), 3.0);
}

}  // namespace
}  // namespace legslam
