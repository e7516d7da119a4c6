#pragma once
// Marginalization for the fixed-lag window. When the window slides past keyframe k, the factors that touch
// k's nodes and nothing newer are folded, with the prior already on k, into one Gaussian prior on the next
// keyframe's nodes (the Schur complement of k's states). Without it the window would start from nodes held
// fixed and forget everything older than the window: slowly observable states, the IMU biases above all,
// would then be estimated from a few seconds of data, and a wrong gyro bias turns into a steady yaw drift.
//
// The prior is linear around the values the nodes had when it was made:
//   r = r0 + J * [d_1; ...; d_n],  d_i = Log(x0_i^-1 x_i) for pose blocks, x_i - x0_i for vector blocks.
#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

namespace legslam {

class MarginalPriorFactor : public ceres::CostFunction {
 public:
  struct Block {
    double* values;           ///< the node's parameter block (owned by the smoother)
    bool is_pose;             ///< 7-parameter PoseManifold block (tangent 6) or a plain vector
    int size;                 ///< parameter count (7 for poses)
    std::vector<double> x0;   ///< linearization point
  };
  MarginalPriorFactor(std::vector<Block> blocks, Eigen::MatrixXd J, Eigen::VectorXd r0);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  const std::vector<Block>& blocks() const { return blocks_; }
  std::vector<double*> parameterPointers() const;
  std::vector<bool> poseMask() const;

 private:
  std::vector<Block> blocks_;
  std::vector<int> offsets_;  ///< tangent offset of each block in J's columns
  Eigen::MatrixXd J_;
  Eigen::VectorXd r0_;
};

/// One factor to fold: a cost function (not owned), its optional loss and its parameter blocks.
struct FactorRef {
  const ceres::CostFunction* cost;
  const ceres::LossFunction* loss;
  std::vector<double*> blocks;
  std::vector<bool> is_pose;
};

/// Folds `factors` (and the previous prior `prior`, may be null) into a prior on the blocks not in
/// `eliminate`: linearizes at the current block values, builds J^T J and J^T r, and takes the Schur
/// complement of the eliminated blocks. Returns null when nothing is left to keep.
std::unique_ptr<MarginalPriorFactor> marginalize(const std::vector<FactorRef>& factors,
                                                 const MarginalPriorFactor* prior,
                                                 const std::vector<double*>& eliminate);

}  // namespace legslam
