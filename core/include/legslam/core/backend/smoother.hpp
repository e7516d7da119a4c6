#pragma once
// The factor graph of both lanes on Ceres. Nodes per keyframe k: LiDAR-lane pose x_k (T_world_base), IMU
// velocity v_k, IMU bias b_k, and, when the kinematic lane is on, the kinematic-lane pose y_k and the LiDAR
// lane's climb bias c_k (climbing_between_factor.hpp) while the legs hold the elevation.
//
// Solver strategy: every keyframe update re-solves only the last `window_keyframes` keyframes (a fixed-lag
// smoother: its cost does not grow with the graph). Factors that leave the window are folded into a Gaussian
// prior on the window's first keyframe (marginal_prior.hpp), so the window keeps what older data said about
// the biases, the velocity and the pose. optimizeAll() solves the whole graph at the end, so the final
// trajectory is the smoothed optimum of every factor ever added.
#include <ceres/ceres.h>

#include <deque>
#include <memory>
#include <vector>

#include "legslam/core/backend/marginal_prior.hpp"
#include "legslam/core/imu/imu_types.hpp"
#include "legslam/core/imu/preintegration.hpp"
#include "legslam/core/math/pose3.hpp"

namespace legslam {

struct SmootherConfig {
  int window_keyframes = 15;      ///< keyframes re-optimized at each update (fixed lag)
  int window_iterations = 8;      ///< Gauss-Newton/LM iterations per update
  int final_iterations = 60;      ///< iterations of the final whole-graph solve
  bool final_batch = true;        ///< solve the whole graph at the end of the run
  /// Solve the whole graph every max(this, keyframes / 10) keyframes (0 = never), for slowly observable
  /// states (IMU biases) that the fixed-lag window only sees a few seconds of; the growing period keeps the
  /// amortized cost flat. Off by default: on the simulated factory loop (200 m, seed 2) it raised max |dz|
  /// from 0.15 to 0.41 m, because earlier scan matches are already baked into the submap.
  int full_every_keyframes = 0;
  int full_iterations = 10;       ///< iterations of those periodic whole-graph solves
  int threads = 1;                ///< Ceres threads (results are deterministic for a given count)
  /// Fold the factors leaving the window into a prior on its first keyframe (true), or hold the nodes just
  /// before the window fixed and forget what came before (false: the gyro bias then stays near its first
  /// estimate and the yaw drifts, 0.7 deg/min on the simulated factory loop).
  bool marginalize = true;
};

/// Which frame the coupling factor's translation residual lives in (see DESIGN.md).
enum class CouplingFrame { kBody, kWorld };

class Smoother {
 public:
  explicit Smoother(const SmootherConfig& config);
  ~Smoother();
  Smoother(const Smoother&) = delete;
  Smoother& operator=(const Smoother&) = delete;

  /// Adds keyframe node(s) with initial values; returns the keyframe index (0, 1, ...).
  int addKeyframe(double t, const Pose3& x, const Eigen::Vector3d& v, const ImuBias& b);
  /// Adds the kinematic-lane node y_k for keyframe k (initial value y) with a prior at y of `gauge_sigmas`
  /// [rot; trans]: the lane's yaw and horizontal position are a free gauge (the world-frame coupling leaves
  /// them uncoupled), and this weak prior on y_k alone fixes it without touching the LiDAR lane.
  void addKinematicNode(int k, const Pose3& y, const Vector6d& gauge_sigmas);
  bool hasKinematicNode(int k) const;

  // Factors. Sigmas follow the [rot; trans] tangent order.
  void addPosePrior(int k, const Pose3& prior, const Vector6d& sigmas);
  void addVelocityPrior(int k, const Eigen::Vector3d& v, double sigma);
  void addBiasPrior(int k, const ImuBias& b, double acc_sigma, double gyro_sigma);
  void addLidarOdometry(int i, int j, const Pose3& Z, const Vector6d& sigmas);
  /// ... with a full square-root information matrix (residual [rot; trans] of Log(Z^-1 x_i^-1 x_j)).
  void addLidarOdometry(int i, int j, const Pose3& Z, const Matrix6d& sqrt_information);
  /// ... whose height also carries the climb bias c_j (climbing_between_factor.hpp); j must have one.
  void addClimbingLidarOdometry(int i, int j, const Pose3& Z, const Matrix6d& sqrt_information);
  /// Gives keyframe k the climb bias c_k: a random walk of `walk_sigma` from c_{k-1} when k-1 has one,
  /// otherwise a fresh start at 0 with `start_sigma` (per metre, both).
  void addLidarClimb(int k, double start_sigma, double walk_sigma);
  bool hasLidarClimb(int k) const;
  void addImu(int i, int j, std::shared_ptr<const ImuPreintegration> preint, const Pose3& T_base_imu);
  /// Leg-odometry relative pose between y_i and y_j (parallel lane) or x_i and x_j (serial design).
  void addLegOdometry(int i, int j, const Pose3& Z, const Vector6d& sigmas, bool on_lidar_lane);
  void addElevationPrior(int k, double z, double sigma);
  /// ... corrected by the odometry tilt `tilt` (read at every solve) over the body-frame distance `walked`,
  /// and moved by `shift` (read at every solve; may be null).
  void addElevationPrior(int k, double z, double sigma, const Eigen::Vector2d& walked,
                         std::shared_ptr<const Eigen::Vector2d> tilt, std::shared_ptr<const double> shift = nullptr);
  void addCoupling(int k, CouplingFrame frame, const Vector6d& sigmas);
  /// Loop closure between x_i and x_j (any two keyframes), with a Cauchy kernel of scale `robust_scale` on
  /// the whitened residual so that one bad loop cannot bend the whole map.
  void addLoopClosure(int i, int j, const Pose3& Z, const Vector6d& sigmas, double robust_scale);
  /// Revisit between x_i (an old keyframe) and x_j, with a Huber kernel of scale `robust_scale`: a drifted
  /// run's first revisits are many sigmas off, and a convex kernel still lets them pull.
  void addRevisit(int i, int j, const Pose3& Z, const Vector6d& sigmas, double robust_scale);
  /// GNSS position on x_k (factors/gnss_position_factor.hpp), with a Huber kernel on the whitened residual.
  void addGnss(int k, const Eigen::Vector3d& p_enu, const Eigen::Matrix3d& covariance_enu,
               std::shared_ptr<const Pose3> T_world_enu, const Eigen::Vector3d& lever, bool use_elevation);

  /// Fixed-lag update over the newest keyframes; returns Ceres' final cost.
  double optimizeWindow();
  /// Whole-graph solve (the final smoothed optimum); iterations <= 0 uses final_iterations.
  double optimizeAll(int iterations = 0);
  /// True when the periodic whole-graph solve is due after the newest keyframe.
  bool fullSolveDue() const;

  int numKeyframes() const { return static_cast<int>(nodes_.size()); }
  size_t numFactors() const { return factors_.size(); }
  /// Times the window's prior was rebuilt (after whole-graph solves and factors reaching behind the window).
  size_t priorRebuilds() const { return prior_rebuilds_; }
  /// Parameter blocks the window's prior is on (a keyframe's x, v, b and its lane's y, c: up to five).
  size_t priorBlocks() const { return prior_ ? prior_->blocks().size() : 0; }
  double time(int k) const { return nodes_[k]->t; }
  Pose3 pose(int k) const;
  Pose3 kinematicPose(int k) const;
  Eigen::Vector3d velocity(int k) const;
  ImuBias bias(int k) const;
  double lidarClimb(int k) const;  ///< c_k (0 where k has none)

 private:
  struct Node {
    double t = 0;
    double x[7];
    double v[3];
    double b[6];
    double y[7];
    double c[1] = {0.0};
    bool has_y = false;
    bool has_c = false;
  };
  struct Factor {
    std::unique_ptr<ceres::CostFunction> cost;
    std::unique_ptr<ceres::LossFunction> loss;
    std::vector<double*> blocks;
    std::vector<int> block_keyframe;  ///< keyframe owning each block
    std::vector<bool> block_is_pose;
    /// Not in prior_ although its oldest keyframe is: a pose-only factor between keyframes more than one
    /// apart (a revisit, a loop) when the prior was rebuilt; solved with that end held fixed instead
    /// (smoother.cpp, slideWindowTo).
    bool old_end_fixed = false;
  };
  enum class Block { kX, kV, kB, kY, kC };
  double* block(int k, Block which);
  void add(ceres::CostFunction* cost, std::initializer_list<std::pair<int, Block>> blocks,
           ceres::LossFunction* loss = nullptr);
  double solve(int first_keyframe, int iterations);
  /// Folds every factor older than keyframe `first` into prior_ (a prior on `first`'s nodes).
  void slideWindowTo(int first);
  int minKeyframe(const Factor& f) const;
  /// Between poses only, and of keyframes more than one apart.
  static bool farPoseFactor(const Factor& f);

  SmootherConfig config_;
  std::deque<std::unique_ptr<Node>> nodes_;
  std::vector<Factor> factors_;
  std::vector<size_t> first_factor_of_keyframe_;  ///< factors_ index of the first factor added with keyframe k
  std::unique_ptr<ceres::Manifold> pose_manifold_;
  int last_full_solve_ = 0;  ///< keyframe count at the last whole-graph solve
  std::unique_ptr<MarginalPriorFactor> prior_;  ///< on keyframe window_start_'s nodes
  int window_start_ = 0;     ///< every factor touching a keyframe before this one is folded into prior_
  /// ... from this keyframe on: prior_ was last rebuilt from here, poses anchored at their estimates. Older
  /// factors that reach into the window (loop closures) are solved with their old keyframes held fixed.
  int prior_origin_ = 0;
  size_t prior_rebuilds_ = 0;
  bool prior_stale_ = false;  ///< a whole-graph solve or an old factor invalidated prior_: rebuild it
};

}  // namespace legslam
