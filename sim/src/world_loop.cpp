// Closed walking paths: rounded polygons (streets), resampling, curvature and distance queries.
#include <algorithm>
#include <cmath>

#include "world_scene.hpp"

namespace legslam::sim {
namespace {

Eigen::Vector2d leftOf(const Eigen::Vector2d& d) { return {-d.y(), d.x()}; }

/// `to` is taken by value: it may be an element of `out`, which the push_backs reallocate.
void appendLine(std::vector<Eigen::Vector2d>& out, const Eigen::Vector2d to, double step) {
  const Eigen::Vector2d from = out.back();
  const int n = std::max(1, static_cast<int>(std::ceil((to - from).norm() / step)));
  for (int k = 1; k <= n; ++k) out.push_back(from + (to - from) * (static_cast<double>(k) / n));
}

}  // namespace

double polylineLength(const std::vector<Eigen::Vector2d>& path) {
  double len = 0.0;
  for (size_t i = 1; i < path.size(); ++i) len += (path[i] - path[i - 1]).norm();
  return len;
}

std::vector<Eigen::Vector2d> roundedPolygon(const std::vector<Eigen::Vector2d>& corners, double radius) {
  constexpr double kStep = 0.1;
  const size_t n = corners.size();
  std::vector<Eigen::Vector2d> out{0.5 * (corners[0] + corners[1])};
  for (size_t k = 1; k <= n; ++k) {
    const Eigen::Vector2d& prev = corners[(k - 1) % n];
    const Eigen::Vector2d& c = corners[k % n];
    const Eigen::Vector2d& next = corners[(k + 1) % n];
    const Eigen::Vector2d d_in = (c - prev).normalized(), d_out = (next - c).normalized();
    const double turn = std::atan2(d_in.x() * d_out.y() - d_in.y() * d_out.x(), d_in.dot(d_out));
    // Keep the arc within the two edges (half of each, as the neighbouring corner needs the other half).
    const double max_tangent = 0.45 * std::min((c - prev).norm(), (next - c).norm());
    const double r = std::min(radius, max_tangent / std::max(std::tan(std::abs(turn) / 2.0), 1e-9));
    const double tangent = r * std::tan(std::abs(turn) / 2.0);
    const Eigen::Vector2d arc_start = c - d_in * tangent;
    appendLine(out, arc_start, kStep);
    if (std::abs(turn) > 1e-9) {
      const double sign = turn > 0 ? 1.0 : -1.0;
      const Eigen::Vector2d centre = arc_start + sign * r * leftOf(d_in);
      const Eigen::Vector2d r0 = arc_start - centre;
      const int m = std::max(2, static_cast<int>(std::ceil(std::abs(turn) * r / kStep)));
      for (int j = 1; j <= m; ++j) {
        const double a = turn * j / m;
        out.push_back(centre + Eigen::Vector2d(std::cos(a) * r0.x() - std::sin(a) * r0.y(),
                                               std::sin(a) * r0.x() + std::cos(a) * r0.y()));
      }
    }
  }
  appendLine(out, out.front(), kStep);
  out.back() = out.front();
  return out;
}

std::vector<Eigen::Vector2d> resampleClosed(const std::vector<Eigen::Vector2d>& dense, double spacing) {
  const double total = polylineLength(dense);
  const int n = std::max(3, static_cast<int>(std::lround(total / spacing)));
  const double step = total / n;
  std::vector<Eigen::Vector2d> out;
  out.reserve(n + 1);
  out.push_back(dense.front());
  size_t seg = 1;
  double seg_start = 0.0;  // arc length at dense[seg - 1]
  for (int k = 1; k < n; ++k) {
    const double s = k * step;
    while (seg + 1 < dense.size() && seg_start + (dense[seg] - dense[seg - 1]).norm() < s) {
      seg_start += (dense[seg] - dense[seg - 1]).norm();
      ++seg;
    }
    const double len = (dense[seg] - dense[seg - 1]).norm();
    const double u = len > 0 ? std::clamp((s - seg_start) / len, 0.0, 1.0) : 0.0;
    out.push_back(dense[seg - 1] + u * (dense[seg] - dense[seg - 1]));
  }
  out.push_back(dense.front());
  return out;
}

double minTurnRadius(const std::vector<Eigen::Vector2d>& path, int stride) {
  const int n = static_cast<int>(path.size()) - 1;  // closed: last == first
  double best = 1e300;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d& a = path[(i - stride + n) % n];
    const Eigen::Vector2d& b = path[i];
    const Eigen::Vector2d& c = path[(i + stride) % n];
    const double area2 = std::abs((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
    if (area2 < 1e-12) continue;
    best = std::min(best, (b - a).norm() * (c - b).norm() * (c - a).norm() / (2.0 * area2));
  }
  return best;
}

void normalizeStart(std::vector<Eigen::Vector2d>& path) {
  const Eigen::Vector2d origin = path.front();
  const Eigen::Vector2d heading = path[1] - path[path.size() - 2];
  const double yaw = std::atan2(heading.y(), heading.x());
  const double c = std::cos(-yaw), s = std::sin(-yaw);
  for (auto& p : path) {
    const Eigen::Vector2d d = p - origin;
    p = {c * d.x() - s * d.y(), s * d.x() + c * d.y()};
  }
  path.back() = path.front() = Eigen::Vector2d::Zero();
}

double distanceToLoop(const std::vector<Eigen::Vector2d>& loop, const Eigen::Vector2d& p) {
  double best = 1e300;
  for (size_t i = 1; i < loop.size(); ++i) {
    const Eigen::Vector2d ab = loop[i] - loop[i - 1];
    const double len2 = ab.squaredNorm();
    const double u = len2 > 0 ? std::clamp((p - loop[i - 1]).dot(ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (loop[i - 1] + u * ab - p).squaredNorm());
  }
  return std::sqrt(best);
}

LoopFrame loopFrameAt(const std::vector<Eigen::Vector2d>& loop, double s) {
  const double total = polylineLength(loop);
  s = std::fmod(s, total);
  if (s < 0) s += total;
  double acc = 0.0;
  for (size_t i = 1; i < loop.size(); ++i) {
    const Eigen::Vector2d ab = loop[i] - loop[i - 1];
    const double len = ab.norm();
    if (acc + len >= s || i + 1 == loop.size()) {
      const double u = len > 0 ? std::clamp((s - acc) / len, 0.0, 1.0) : 0.0;
      const Eigen::Vector2d t = len > 0 ? Eigen::Vector2d(ab / len) : Eigen::Vector2d::UnitX();
      return {loop[i - 1] + u * ab, t, leftOf(t)};
    }
    acc += len;
  }
  return {loop.front(), Eigen::Vector2d::UnitX(), Eigen::Vector2d::UnitY()};
}

std::vector<Eigen::Vector2d> wobblyLoop(WorldRng& rng, double target) {
  // A wobbly closed curve r(theta) = R (1 + sum_k a_k cos(k theta + phi_k)), softened until it turns gently.
  struct Harmonic {
    int k;
    double a, phi;
  };
  std::vector<Harmonic> harmonics = {{2, rng.uniform(0.10, 0.20), rng.uniform(0, 2 * M_PI)},
                                     {3, rng.uniform(0.03, 0.07), rng.uniform(0, 2 * M_PI)},
                                     {5, rng.uniform(0.005, 0.015), rng.uniform(0, 2 * M_PI)}};
  std::vector<Eigen::Vector2d> loop;
  for (int attempt = 0; attempt < 20; ++attempt) {
    double radius = target / (2 * M_PI);
    for (int iter = 0; iter < 4; ++iter) {
      std::vector<Eigen::Vector2d> dense;
      const int n = std::max(2000, static_cast<int>(target * 10));
      for (int i = 0; i <= n; ++i) {
        const double th = -M_PI / 2 + 2 * M_PI * i / n;  // start at the bottom, heading +x
        double r = 1.0;
        for (const auto& h : harmonics) r += h.a * std::cos(h.k * th + h.phi);
        dense.emplace_back(radius * r * std::cos(th), radius * r * std::sin(th));
      }
      dense.back() = dense.front();
      radius *= target / polylineLength(dense);
      loop = resampleClosed(dense, 0.5);
    }
    if (minTurnRadius(loop, 8) >= 4.0) break;
    for (auto& h : harmonics) h.a *= 0.8;
  }
  normalizeStart(loop);
  return loop;
}

}  // namespace legslam::sim
