#pragma once
// Wall-clock milliseconds for the per-stage timings in EstimatorDiagnostics.
#include <chrono>

namespace legslam {

using Clock = std::chrono::steady_clock;

/// Milliseconds since `start`.
inline double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace legslam
