#include "legslam/core/kinematic/chain_jump.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>

namespace legslam {

std::optional<ChainJump> fitChainJump(const std::vector<double>& times, const std::vector<double>& odometry_z,
                                      const std::vector<double>& imu_z, double earliest, double min_side) {
  const size_t n = times.size();
  if (n < 8 || odometry_z.size() != n || imu_z.size() != n) return std::nullopt;
  const double t0 = times.front(), span = times.back() - t0;
  if (!(span > 2 * min_side)) return std::nullopt;
  // Residual r = a + b u + c u^2 + h H(u - s), u the time in the interval scaled to [0, 1] (well conditioned).
  std::vector<double> u(n), r(n);
  for (size_t i = 0; i < n; ++i) {
    u[i] = (times[i] - t0) / span;
    r[i] = odometry_z[i] - imu_z[i];
  }
  // A sharp step, though a slip builds up over ~0.2 s: the fit then takes ~0.7 of a slip's jump (the parabola
  // the rest), but the chain's own step errors, ramped in over each stance, look less like it than they look
  // like a smooth ramp (on the simulated factory loop a ramp-shaped step put 48 of 664 exact keyframes over
  // the 0.01 m gate, this one 3).
  std::optional<ChainJump> best;
  double best_rss = 0;
  for (size_t s = 1; s < n; ++s) {
    const double at = 0.5 * (times[s - 1] + times[s]);
    if (at <= earliest || times[s - 1] - t0 < min_side || times.back() - times[s] < min_side) continue;
    Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
    Eigen::Vector4d b = Eigen::Vector4d::Zero();
    double rr = 0;
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector4d phi(1.0, u[i], u[i] * u[i], i >= s ? 1.0 : 0.0);
      A += phi * phi.transpose();
      b += phi * r[i];
      rr += r[i] * r[i];
    }
    const Eigen::Vector4d x = A.ldlt().solve(b);
    const double rss = rr - x.dot(b);  // the least-squares residual sum of squares
    if (!best || rss < best_rss) {
      best_rss = rss;
      best = ChainJump{x[3], at};
    }
  }
  return best;
}

}  // namespace legslam
