#pragma once
// Elevation prior on a pose block: r = (t_z - z) / sigma, t_z the world z of the base origin.
#include <ceres/sized_cost_function.h>

namespace legslam {

class ElevationPriorFactor : public ceres::SizedCostFunction<1, 7> {
 public:
  ElevationPriorFactor(double z, double sigma);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double z_;
  double inv_sigma_;
};

}  // namespace legslam
