#include "legslam/eval/alignment.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <string>

#include "legslam/core/error.hpp"

namespace legslam::eval {

Pose3 umeyamaAlignment(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst) {
  if (src.size() != dst.size()) {
    throw Error("umeyamaAlignment: " + std::to_string(src.size()) + " source points but " +
                std::to_string(dst.size()) + " destination points (expected equal counts)");
  }
  if (src.empty()) throw Error("umeyamaAlignment: no point pairs (expected at least 1)");
  const double n = static_cast<double>(src.size());
  Eigen::Vector3d mean_src = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_dst = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < src.size(); ++i) {
    mean_src += src[i];
    mean_dst += dst[i];
  }
  mean_src /= n;
  mean_dst /= n;

  // Cross-covariance of the centred point sets.
  Eigen::Matrix3d sigma = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < src.size(); ++i) sigma += (dst[i] - mean_dst) * (src[i] - mean_src).transpose();
  sigma /= n;

  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d s = Eigen::Matrix3d::Identity();
  // A reflection would fit better when the determinants disagree; flip the weakest axis instead.
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s(2, 2) = -1.0;
  const Eigen::Matrix3d rotation = svd.matrixU() * s * svd.matrixV().transpose();
  return Pose3(rotation, mean_dst - rotation * mean_src);
}

Eigen::Quaterniond yawRotation(double yaw) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
}

Pose3 startAlignment(const Pose3& est_first, const Pose3& gt_first) {
  const Eigen::Quaterniond q = yawRotation(yawOf(gt_first.q) - yawOf(est_first.q));
  return Pose3(q, gt_first.t - q * est_first.t);
}

}  // namespace legslam::eval
