#include "legslam/core/lidar/plane_fit.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace legslam {

void neighbourMoments(const std::vector<Eigen::Vector3f>& pts, const Neighbors& nb, Eigen::Vector3d* mean,
                      Eigen::Matrix3d* cov) {
  mean->setZero();
  for (int j = 0; j < nb.count; ++j) *mean += pts[nb.index[j]].cast<double>();
  *mean /= std::max(1, nb.count);
  cov->setZero();
  for (int j = 0; j < nb.count; ++j) {
    const Eigen::Vector3d d = pts[nb.index[j]].cast<double>() - *mean;
    *cov += d * d.transpose();
  }
  *cov /= std::max(1, nb.count);
}

bool fitPlane(const std::vector<Eigen::Vector3f>& pts, const Neighbors& nb, const PlaneFitConfig& cfg,
              Eigen::Vector3d* centroid, Eigen::Vector3d* normal) {
  if (nb.count < 3) return false;
  Eigen::Matrix3d cov;
  neighbourMoments(pts, nb, centroid, &cov);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(cov);
  const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
  if (lambda(1) < cfg.min_spread_ratio * lambda(2)) return false;
  if (lambda(0) > cfg.max_thickness_ratio * lambda(1)) return false;
  const Eigen::Vector3d e1 = eig.eigenvectors().col(1);
  const double side_eps = 0.1 * std::sqrt(std::max(lambda(1), 0.0));
  int below = 0, above = 0;
  for (int j = 0; j < nb.count; ++j) {
    const double s = e1.dot(pts[nb.index[j]].cast<double>() - *centroid);
    below += s < -side_eps;
    above += s > side_eps;
  }
  if (std::min(below, above) < cfg.min_side_support) return false;
  *normal = eig.eigenvectors().col(0);
  for (int j = 0; j < nb.count; ++j) {
    if (std::abs(normal->dot(pts[nb.index[j]].cast<double>() - *centroid)) > cfg.max_residual) return false;
  }
  return true;
}

}  // namespace legslam
