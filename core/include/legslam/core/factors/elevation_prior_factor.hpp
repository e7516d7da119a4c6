#pragma once
// Elevation prior on a pose block: r = (t_z - z) / sigma, t_z the world z of the base origin. With a tilt
// correction, z is the contact chain's height less the climb its attitude bias e caused over the body-frame
// distance S walked, z - (e_x S_y - e_y S_x); e is shared with the kinematic lane, which refines it between
// solves, so every prior still in the window follows the latest estimate. A shift, also shared and read at
// every solve, moves z when a loop closure finds how far the chain had drifted (kinematic_lane.hpp).
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <memory>

namespace legslam {

class ElevationPriorFactor : public ceres::SizedCostFunction<1, 7> {
 public:
  ElevationPriorFactor(double z, double sigma);
  ElevationPriorFactor(double z, double sigma, const Eigen::Vector2d& walked,
                       std::shared_ptr<const Eigen::Vector2d> tilt, std::shared_ptr<const double> shift = nullptr);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double z_;
  double inv_sigma_;
  Eigen::Vector2d walked_{Eigen::Vector2d::Zero()};
  std::shared_ptr<const Eigen::Vector2d> tilt_;
  std::shared_ptr<const double> shift_;
};

}  // namespace legslam
