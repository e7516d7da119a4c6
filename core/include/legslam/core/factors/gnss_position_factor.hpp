#pragma once
// GNSS position on a LiDAR-lane pose: r = S * (T_world_enu * p_enu - (t + R * lever)), S = L^-1 with
// L L^T the fix's covariance (rotated into the world frame). `T_world_enu` is shared with the estimator,
// which refits it (yaw and translation) as the run goes on; the factor reads it at each evaluation.
// With `use_elevation` false only the horizontal components count.
#include <ceres/sized_cost_function.h>

#include <memory>

#include "legslam/core/math/pose3.hpp"

namespace legslam {

class GnssPositionFactor : public ceres::SizedCostFunction<3, 7> {
 public:
  GnssPositionFactor(const Eigen::Vector3d& p_enu, const Eigen::Matrix3d& covariance_enu,
                     std::shared_ptr<const Pose3> T_world_enu, const Eigen::Vector3d& lever, bool use_elevation);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector3d p_enu_, lever_;
  Eigen::Matrix3d covariance_enu_;
  std::shared_ptr<const Pose3> T_world_enu_;
  bool use_elevation_;
};

}  // namespace legslam
