#include "legslam/core/backend/smoother.hpp"

#include <ceres/normal_prior.h>

#include <algorithm>
#include <stdexcept>

#include "legslam/core/factors/between_factor.hpp"
#include "legslam/core/factors/bias_prior_factor.hpp"
#include "legslam/core/factors/bias_random_walk_factor.hpp"
#include "legslam/core/factors/climbing_between_factor.hpp"
#include "legslam/core/factors/elevation_prior_factor.hpp"
#include "legslam/core/factors/gnss_position_factor.hpp"
#include "legslam/core/factors/imu_factor.hpp"
#include "legslam/core/factors/pose_manifold.hpp"
#include "legslam/core/factors/pose_prior_factor.hpp"
#include "legslam/core/factors/velocity_prior_factor.hpp"
#include "legslam/core/factors/world_frame_coupling_factor.hpp"

namespace legslam {

namespace {
Matrix6d sqrtInformation(const Vector6d& sigmas) { return sigmas.cwiseInverse().asDiagonal(); }

/// Keyframes folded into a rebuilt prior: enough IMU for the biases (200 s at a keyframe a second).
constexpr int kPriorRebuildSpan = 200;
/// How firmly a rebuilt prior holds the poses it folds (rad, m): as solved, the older graph fixed.
const Vector6d kAnchorSigmas = (Vector6d() << 1e-4, 1e-4, 1e-4, 1e-3, 1e-3, 1e-3).finished();

/// r = (b - a) / sigma: a scalar state's random-walk step.
struct ScalarWalk {
  double inv_sigma;
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    r[0] = (b[0] - a[0]) * inv_sigma;
    return true;
  }
};
}  // namespace

Smoother::Smoother(const SmootherConfig& config) : config_(config), pose_manifold_(new PoseManifold) {}
Smoother::~Smoother() = default;

int Smoother::addKeyframe(double t, const Pose3& x, const Eigen::Vector3d& v, const ImuBias& b) {
  auto node = std::make_unique<Node>();
  node->t = t;
  poseToParams(x, node->x);
  Eigen::Map<Eigen::Vector3d>(node->v) = v;
  Eigen::Map<Eigen::Vector3d>(node->b) = b.acc;
  Eigen::Map<Eigen::Vector3d>(node->b + 3) = b.gyro;
  poseToParams(x, node->y);
  nodes_.push_back(std::move(node));
  first_factor_of_keyframe_.push_back(factors_.size());
  return static_cast<int>(nodes_.size()) - 1;
}

void Smoother::addKinematicNode(int k, const Pose3& y, const Vector6d& gauge_sigmas) {
  poseToParams(y, nodes_[k]->y);
  nodes_[k]->has_y = true;
  add(new PosePriorFactor(y, sqrtInformation(gauge_sigmas)), {{k, Block::kY}});
}

bool Smoother::hasKinematicNode(int k) const { return k >= 0 && k < numKeyframes() && nodes_[k]->has_y; }

double* Smoother::block(int k, Block which) {
  Node& n = *nodes_[k];
  switch (which) {
    case Block::kX: return n.x;
    case Block::kV: return n.v;
    case Block::kB: return n.b;
    case Block::kY: return n.y;
    case Block::kC: return n.c;
  }
  return nullptr;
}

void Smoother::add(ceres::CostFunction* cost, std::initializer_list<std::pair<int, Block>> blocks,
                   ceres::LossFunction* loss) {
  Factor f;
  f.cost.reset(cost);
  f.loss.reset(loss);
  for (const auto& [k, which] : blocks) {
    f.blocks.push_back(block(k, which));
    f.block_keyframe.push_back(k);
    f.block_is_pose.push_back(which == Block::kX || which == Block::kY);
  }
  // A factor reaching behind the window (a short loop closure, a LiDAR step over a lost stretch) changes what
  // the prior summarizes; one reaching behind the prior's origin is not in it.
  const int m = minKeyframe(f);
  if (m >= prior_origin_ && m < window_start_) prior_stale_ = true;
  factors_.push_back(std::move(f));
}

void Smoother::addPosePrior(int k, const Pose3& prior, const Vector6d& sigmas) {
  add(new PosePriorFactor(prior, sqrtInformation(sigmas)), {{k, Block::kX}});
}

void Smoother::addVelocityPrior(int k, const Eigen::Vector3d& v, double sigma) {
  add(new VelocityPriorFactor(v, sigma), {{k, Block::kV}});
}

void Smoother::addBiasPrior(int k, const ImuBias& b, double acc_sigma, double gyro_sigma) {
  add(new BiasPriorFactor(b, acc_sigma, gyro_sigma), {{k, Block::kB}});
}

void Smoother::addLidarOdometry(int i, int j, const Pose3& Z, const Vector6d& sigmas) {
  add(new BetweenFactor(Z, sqrtInformation(sigmas)), {{i, Block::kX}, {j, Block::kX}});
}

void Smoother::addLidarOdometry(int i, int j, const Pose3& Z, const Matrix6d& sqrt_information) {
  add(new BetweenFactor(Z, sqrt_information), {{i, Block::kX}, {j, Block::kX}});
}

void Smoother::addClimbingLidarOdometry(int i, int j, const Pose3& Z, const Matrix6d& sqrt_information) {
  if (!hasLidarClimb(j)) throw std::logic_error("addClimbingLidarOdometry: keyframe without a climb bias");
  add(new ClimbingBetweenFactor(Z, sqrt_information), {{i, Block::kX}, {j, Block::kX}, {j, Block::kC}});
}

void Smoother::addLidarClimb(int k, double start_sigma, double walk_sigma) {
  Node& n = *nodes_[k];
  n.has_c = true;
  if (hasLidarClimb(k - 1)) {
    n.c[0] = nodes_[k - 1]->c[0];
    // c_k - c_{k-1} ~ N(0, walk_sigma^2)
    add(new ceres::AutoDiffCostFunction<ScalarWalk, 1, 1, 1>(new ScalarWalk{1.0 / walk_sigma}),
        {{k - 1, Block::kC}, {k, Block::kC}});
  } else {
    n.c[0] = 0.0;
    const ceres::Matrix A = ceres::Matrix::Constant(1, 1, 1.0 / start_sigma);
    add(new ceres::NormalPrior(A, ceres::Vector::Zero(1)), {{k, Block::kC}});
  }
}

bool Smoother::hasLidarClimb(int k) const { return k >= 0 && k < numKeyframes() && nodes_[k]->has_c; }

void Smoother::addImu(int i, int j, std::shared_ptr<const ImuPreintegration> preint, const Pose3& T_base_imu) {
  const double dt = preint->deltaT();
  const ImuNoiseParams params = preint->params();
  add(new ImuFactor(std::move(preint), T_base_imu),
      {{i, Block::kX}, {i, Block::kV}, {j, Block::kX}, {j, Block::kV}, {i, Block::kB}});
  add(new BiasRandomWalkFactor(dt, params), {{i, Block::kB}, {j, Block::kB}});
}

void Smoother::addLegOdometry(int i, int j, const Pose3& Z, const Vector6d& sigmas, bool on_lidar_lane) {
  const Block b = on_lidar_lane ? Block::kX : Block::kY;
  add(new BetweenFactor(Z, sqrtInformation(sigmas)), {{i, b}, {j, b}});
}

void Smoother::addElevationPrior(int k, double z, double sigma) {
  add(new ElevationPriorFactor(z, sigma), {{k, Block::kY}});
}

void Smoother::addElevationPrior(int k, double z, double sigma, const Eigen::Vector2d& walked,
                                 std::shared_ptr<const Eigen::Vector2d> tilt, std::shared_ptr<const double> shift) {
  add(new ElevationPriorFactor(z, sigma, walked, std::move(tilt), std::move(shift)), {{k, Block::kY}});
}

void Smoother::addCoupling(int k, CouplingFrame frame, const Vector6d& sigmas) {
  if (frame == CouplingFrame::kBody) {
    add(new BetweenFactor(Pose3::identity(), sqrtInformation(sigmas)), {{k, Block::kX}, {k, Block::kY}});
  } else {
    add(new WorldFrameCouplingFactor(sigmas), {{k, Block::kX}, {k, Block::kY}});
  }
}

int Smoother::minKeyframe(const Factor& f) const {
  return *std::min_element(f.block_keyframe.begin(), f.block_keyframe.end());
}

bool Smoother::farPoseFactor(const Factor& f) {
  const auto [lo, hi] = std::minmax_element(f.block_keyframe.begin(), f.block_keyframe.end());
  const bool poses_only = std::all_of(f.block_is_pose.begin(), f.block_is_pose.end(), [](bool p) { return p; });
  return *hi - *lo > 1 && poses_only;
}

void Smoother::slideWindowTo(int first) {
  // Rebuild the prior at the current values from kPriorRebuildSpan keyframes before the window, with those
  // keyframes' poses anchored at their estimates: the poses already hold what came before (loop corrections
  // included; the span's own odometry, bent by a loop, would pull the window back to dead reckoning), and the
  // span's IMU still tells the velocity and biases. From the first keyframe instead, each rebuild would cost
  // the whole graph, and every loop closure folded in would tie its far end into the prior, which grows
  // dense along a revisit (a loop every 5 keyframes made the update after a loop 6.9 s at 600 keyframes,
  // 14 ms with the span; bench BM_BackendLoopClosure).
  // A rebuild does not fold pose-only factors between keyframes more than one apart (revisits, loops, a
  // LiDAR step over a lost stretch): its poses are anchored, and folded they would tie every later pose they
  // reach into the prior, which grew dense (60 m laps with revisits to the last lap: ~60 poses, rebuilt at
  // every keyframe, 20 times slower than real time). They are solved with their old end fixed while their
  // other end is in the window, as those behind the origin are.
  int anchored_until = 0;
  const bool rebuild = prior_stale_;
  if (prior_stale_) {
    prior_.reset();
    window_start_ = prior_origin_ = std::max(0, first - kPriorRebuildSpan);
    if (prior_origin_ > 0) anchored_until = first;
    prior_stale_ = false;
    ++prior_rebuilds_;
  }
  if (window_start_ >= first) return;
  // The factors to fold, by the keyframe they leave with (their oldest), in one pass: a factor whose oldest
  // keyframe is m was added after m was created.
  std::vector<std::vector<FactorRef>> fold(static_cast<size_t>(first - window_start_));
  for (size_t i = first_factor_of_keyframe_[window_start_]; i < factors_.size(); ++i) {
    Factor& f = factors_[i];
    const int m = minKeyframe(f);
    if (m < window_start_ || m >= first) continue;
    f.old_end_fixed = rebuild && farPoseFactor(f);
    if (!f.old_end_fixed) {
      fold[static_cast<size_t>(m - window_start_)].push_back({f.cost.get(), f.loss.get(), f.blocks, f.block_is_pose});
    }
  }
  std::vector<std::unique_ptr<ceres::CostFunction>> anchors;
  for (; window_start_ < first; ++window_start_) {
    const int k = window_start_;
    auto& factors = fold[static_cast<size_t>(k - (first - static_cast<int>(fold.size())))];
    if (k < anchored_until) {
      anchors.push_back(std::make_unique<PosePriorFactor>(pose(k), sqrtInformation(kAnchorSigmas)));
      factors.push_back({anchors.back().get(), nullptr, {block(k, Block::kX)}, {true}});
    }
    std::vector<double*> eliminate{block(k, Block::kX), block(k, Block::kV), block(k, Block::kB)};
    if (nodes_[k]->has_y) eliminate.push_back(block(k, Block::kY));
    if (nodes_[k]->has_c) eliminate.push_back(block(k, Block::kC));
    prior_ = marginalize(factors, prior_.get(), eliminate);
  }
}

void Smoother::addLoopClosure(int i, int j, const Pose3& Z, const Vector6d& sigmas, double robust_scale) {
  add(new BetweenFactor(Z, sqrtInformation(sigmas)), {{i, Block::kX}, {j, Block::kX}},
      new ceres::CauchyLoss(robust_scale));
}

void Smoother::addRevisit(int i, int j, const Pose3& Z, const Vector6d& sigmas, double robust_scale) {
  add(new BetweenFactor(Z, sqrtInformation(sigmas)), {{i, Block::kX}, {j, Block::kX}},
      new ceres::HuberLoss(robust_scale));
}

void Smoother::addGnss(int k, const Eigen::Vector3d& p_enu, const Eigen::Matrix3d& covariance_enu,
                       std::shared_ptr<const Pose3> T_world_enu, const Eigen::Vector3d& lever, bool use_elevation) {
  add(new GnssPositionFactor(p_enu, covariance_enu, std::move(T_world_enu), lever, use_elevation), {{k, Block::kX}},
      new ceres::HuberLoss(3.0));
}

double Smoother::solve(int first_keyframe, int iterations) {
  if (nodes_.empty()) return 0.0;
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.enable_fast_removal = false;
  ceres::Problem problem(po);
  const bool with_prior = config_.marginalize && first_keyframe > 0;
  if (with_prior) {
    slideWindowTo(first_keyframe);
    if (prior_) {
      const std::vector<double*> blocks = prior_->parameterPointers();
      problem.AddResidualBlock(prior_.get(), nullptr, blocks);
      for (const auto& b : prior_->blocks())
        if (b.is_pose) problem.SetManifold(b.values, pose_manifold_.get());
    }
  }
  // Every factor touching a keyframe >= first_keyframe was added after that keyframe was created. Older
  // keyframes are held fixed; the factors that folded into the prior are in it already.
  const size_t first_factor = first_factor_of_keyframe_[first_keyframe];
  for (size_t i = first_factor; i < factors_.size(); ++i) {
    Factor& f = factors_[i];
    const int kmax = *std::max_element(f.block_keyframe.begin(), f.block_keyframe.end());
    if (kmax < first_keyframe) continue;
    const int m = minKeyframe(f);
    if (with_prior && m >= prior_origin_ && m < first_keyframe && !f.old_end_fixed) continue;
    problem.AddResidualBlock(f.cost.get(), f.loss.get(), f.blocks);
    for (size_t b = 0; b < f.blocks.size(); ++b) {
      if (f.block_is_pose[b]) problem.SetManifold(f.blocks[b], pose_manifold_.get());
      if (f.block_keyframe[b] < first_keyframe) problem.SetParameterBlockConstant(f.blocks[b]);
    }
  }
  if (problem.NumResidualBlocks() == 0) return 0.0;
  ceres::Solver::Options options;
  // The graph is a band (each keyframe links to its neighbours only): sparse Cholesky. Eigen's sparse
  // Cholesky has less per-solve overhead than SuiteSparse on the small fixed-lag window.
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  options.sparse_linear_algebra_library_type =
      first_keyframe > 0 ? ceres::EIGEN_SPARSE : ceres::SUITE_SPARSE;
  options.max_num_iterations = iterations;
  options.num_threads = config_.threads;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  return summary.final_cost;
}

double Smoother::optimizeWindow() {
  const int first = std::max(0, numKeyframes() - config_.window_keyframes);
  return solve(first, config_.window_iterations);
}

double Smoother::optimizeAll(int iterations) {
  last_full_solve_ = numKeyframes();
  prior_stale_ = true;  // the prior's linearization points moved
  return solve(0, iterations > 0 ? iterations : config_.final_iterations);
}

bool Smoother::fullSolveDue() const {
  if (config_.full_every_keyframes <= 0) return false;
  const int period = std::max(config_.full_every_keyframes, numKeyframes() / 10);
  return numKeyframes() - last_full_solve_ >= period;
}

Pose3 Smoother::pose(int k) const { return poseFromParams(nodes_[k]->x); }
Pose3 Smoother::kinematicPose(int k) const { return poseFromParams(nodes_[k]->y); }
Eigen::Vector3d Smoother::velocity(int k) const { return Eigen::Map<const Eigen::Vector3d>(nodes_[k]->v); }
double Smoother::lidarClimb(int k) const { return nodes_[k]->c[0]; }
ImuBias Smoother::bias(int k) const {
  ImuBias b;
  b.acc = Eigen::Map<const Eigen::Vector3d>(nodes_[k]->b);
  b.gyro = Eigen::Map<const Eigen::Vector3d>(nodes_[k]->b + 3);
  return b;
}

}  // namespace legslam
