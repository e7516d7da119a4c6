#include "legslam/core/lidar/deskew.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "legslam/core/math/fold.hpp"

namespace legslam {

void deskewScan(Scan& scan, const std::function<Pose3(double dt)>& T_ref_at, const DeskewConfig& config) {
  if (!scan.has_time || scan.points.empty() || !T_ref_at) return;
  using Span = std::pair<float, float>;  // earliest and latest point time
  const float t0 = scan.points.front().time;
  const auto [t_min, t_max] = fold4(
      scan.points.size(), Span{t0, t0},
      [&](size_t i) { return Span{scan.points[i].time, scan.points[i].time}; },
      [](const Span& a, const Span& b) { return Span{std::min(a.first, b.first), std::max(a.second, b.second)}; });
  const double span = double(t_max) - double(t_min);
  const double spacing = config.knot_spacing > 0 ? config.knot_spacing : 0.01;
  const int intervals = std::max(1, static_cast<int>(std::ceil(span / spacing)));
  const double step = span > 0 ? span / intervals : 1.0;
  std::vector<Pose3> knots(intervals + 1);
  for (int k = 0; k <= intervals; ++k) knots[k] = T_ref_at(double(t_min) + k * step);

  // Interpolating per point with slerp is costly; split each interval into fine sub-knots instead, linear
  // interpolation of the rotation between two sub-knots is exact to well below a micro-radian.
  constexpr int kSub = 8;
  const int fine_count = intervals * kSub + 1;
  std::vector<Eigen::Matrix3f> R(fine_count);
  std::vector<Eigen::Vector3f> t(fine_count);
  for (int k = 0; k < intervals; ++k) {
    for (int s = 0; s < kSub; ++s) {
      const Pose3 T = interpolate(knots[k], knots[k + 1], double(s) / kSub);
      R[k * kSub + s] = T.R().cast<float>();
      t[k * kSub + s] = T.t.cast<float>();
    }
  }
  R.back() = knots.back().R().cast<float>();
  t.back() = knots.back().t.cast<float>();

  const double fine_step = step / kSub;
  for (auto& p : scan.points) {
    const double u = span > 0 ? (double(p.time) - double(t_min)) / fine_step : 0.0;
    const int i = std::clamp(static_cast<int>(u), 0, fine_count - 2);  // u >= 0: truncation is floor
    const float a = static_cast<float>(std::clamp(u - i, 0.0, 1.0));
    const Eigen::Vector3f x(p.x, p.y, p.z);
    const Eigen::Vector3f q0 = R[i] * x + t[i];
    const Eigen::Vector3f q = (1 - a) * q0 + a * (R[i + 1] * x + t[i + 1]);
    p.x = q.x();
    p.y = q.y();
    p.z = q.z();
  }
}

void deskewScanAlongKnots(Scan& scan, const std::vector<double>& knots, const std::vector<Pose3>& world_at) {
  const Pose3 ref_inv = world_at.front().inverse();
  deskewScan(scan, [&](double dt) {
    if (dt <= knots.front()) return Pose3::identity();
    for (size_t i = 1; i < knots.size(); ++i) {
      if (dt <= knots[i]) {
        const double s = (dt - knots[i - 1]) / std::max(1e-9, knots[i] - knots[i - 1]);
        return ref_inv * interpolate(world_at[i - 1], world_at[i], s);
      }
    }
    return ref_inv * world_at.back();
  });
}

}  // namespace legslam
