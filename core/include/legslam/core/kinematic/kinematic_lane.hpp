#pragma once
// The kinematic lane of the paper's Fig. 2: nodes y_k at the keyframe times, each coupled to the LiDAR lane's
// x_k, chained by the gait controller's leg odometry and held by elevation priors from its contact chain.
//
// Beyond the paper, the lane corrects what a real controller's odometry gets wrong before it reaches the graph:
// - tilt: a controller levelled by a MEMS IMU reports roll/pitch off by a body-fixed bias, and its contact
//   chain climbs by that tilt times the distance walked (0.2 deg is 0.35 m per 100 m). The lane fits the bias
//   from the odometry's roll/pitch against the LiDAR-inertial lane's, apart from that lane's own map tilt
//   (odometry_tilt.hpp), and removes the climb it causes from every step and elevation prior.
// - slips: a sudden jump of the odometry's height against the IMU's vertical motion between two keyframes
//   (chain_jump.hpp), or a step whose height change disagrees with the LiDAR's measured step by more than a
//   gate (a slip is sudden, the LiDAR lane's own drift slow), is a slip: the lane drops its height jump from the
//   elevation chain and down-weights the step.
// docs/kinematic_lane.md has the figures and the limits.
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "legslam/core/backend/smoother.hpp"
#include "legslam/core/kinematic/chain_jump.hpp"
#include "legslam/core/kinematic/leg_odometry_buffer.hpp"
#include "legslam/core/kinematic/odometry_tilt.hpp"

namespace legslam {

/// kOff: LiDAR-inertial baseline. kSerial: the paper's rejected design, leg odometry on the LiDAR lane's own
/// nodes. kParallel: the paper's design. kSymmetric (beyond the paper): the kinematic lane is coupled to the
/// LiDAR lane in all six degrees of freedom (symmetric_coupling_sigmas, body frame), and its leg-odometry
/// steps are weighted by the odometry's own covariance growth (contact quality) when it reports one.
enum class FusionMode { kOff, kSerial, kParallel, kSymmetric };
const char* toString(FusionMode mode);
FusionMode fusionModeFromString(const std::string& s);  ///< throws legslam::Error for an unknown name
/// The modes whose kinematic lane gives the LiDAR lane its elevation (its own y_k nodes, coupled in z).
inline bool holdsElevation(FusionMode mode) { return mode == FusionMode::kParallel || mode == FusionMode::kSymmetric; }

/// Slip detection on the odometry's steps against the LiDAR lane's (keyframes whose scans were registered).
struct SlipDetectionConfig {
  bool enabled = true;
  double z_gate = 0.04;        ///< m, height disagreement of one keyframe step that counts as a slip
  /// m, a jump of the odometry's height against the IMU's between two keyframes that counts as a slip (0: the
  /// IMU check is off). The simulated contact chain's own per-step error is 4 mm.
  double imu_gate = 0.01;
  /// A disagreement the LiDAR check finds is a slip only where the IMU check ran and sees at least this
  /// fraction of it, with the same sign, in the odometry's height change against the IMU's over the same
  /// keyframe step (ChainJump::step_change): a chain that slipped moved against the IMU, a LiDAR step that
  /// jumped (a moving person in view, the map re-aligning on a revisit) did not. 0: the LiDAR check alone.
  /// The IMU is propagated from the keyframe's velocity, which follows the lane that holds the elevation: with
  /// the FK odometry's tight priors that is the chain, and a steady drift of the chain then looks like the
  /// IMU's too, so 0 here (the FK odometry's default) and 0.25 for a gait controller's odometry
  /// (io::useSourceElevationDefaults).
  double imu_confirm = 0.0;
  double xy_gate = 0.10;       ///< m, horizontal disagreement (plus xy_fraction of the step) that does
  double xy_fraction = 0.10;
  double inflation = 10.0;     ///< the step's sigmas are multiplied by this after a slip
};

/// A coupling sigma that leaves its axis uncoupled (`.inf` in the config).
inline constexpr double kUncoupled = std::numeric_limits<double>::infinity();

/// [rot rad; trans m] of the prior that holds each kinematic node at its odometry guess in the axes the
/// coupling leaves free (yaw, x, y in the world frame). Weak: the odometry steps and elevation priors decide
/// the node's pose; the prior only makes the lane's gauge definite for the solver and the marginalisation.
inline const Vector6d kKinematicGaugeSigmas = (Vector6d() << 10.0, 10.0, 10.0, 1000.0, 1000.0, 1000.0).finished();

struct KinematicConfig {
  FusionMode mode = FusionMode::kParallel;
  /// World-frame z by default: on the simulated 706 m factory loop the body-frame coupling with the paper's
  /// loose sigmas let the kinematic lane drift tens of metres sideways, and its body-frame z then mixed that
  /// offset with the tilt (max |dz| 3.8 m); the world-frame coupling held it to 0.15 m (docs/results.md).
  CouplingFrame coupling_frame = CouplingFrame::kWorld;
  /// Coupling sigmas [rot x3 rad; trans x3 m] of the body-frame variant: tight on z, loose elsewhere (the
  /// paper's selective noise).
  Vector6d body_coupling_sigmas = (Vector6d() << 1.0, 1.0, 1.0, 10.0, 10.0, 0.02).finished();
  /// ... and of the world-frame variant: only world z couples; an infinite sigma leaves its axis uncoupled.
  /// Any finite sigma on yaw or the horizontal position drags the LiDAR lane towards the kinematic lane, whose
  /// heading drifts with the odometry's: even at 10 rad and 1000 m, the fixed-lag window, solve after solve, turned
  /// the LiDAR lane's heading by 15 deg over a 4 km street (docs/kinematic_lane.md). The kinematic node's
  /// uncoupled axes are held by its gauge prior instead (kKinematicGaugeSigmas).
  Vector6d world_coupling_sigmas = (Vector6d() << kUncoupled, kUncoupled, kUncoupled, kUncoupled, kUncoupled, 0.02).finished();
  const Vector6d& couplingSigmas() const {
    return coupling_frame == CouplingFrame::kBody ? body_coupling_sigmas : world_coupling_sigmas;
  }
  /// Coupling sigmas of the symmetric mode [rot x3 rad; trans x3 m], body frame: all six axes count.
  Vector6d symmetric_coupling_sigmas = (Vector6d() << 0.01, 0.01, 0.01, 0.05, 0.05, 0.02).finished();
  /// Floor on the covariance-derived step sigmas of the symmetric mode [rot; trans] (a step that the
  /// odometry calls perfect still has this much noise).
  Vector6d min_step_sigmas = (Vector6d() << 0.002, 0.002, 0.002, 0.01, 0.01, 0.005).finished();
  /// leg-odometry between-factor sigmas per keyframe step [rot; trans]
  Vector6d odometry_sigmas = (Vector6d() << 0.01, 0.01, 0.02, 0.05, 0.05, 0.01).finished();
  /// m, added to the z sigma of the LiDAR lane's steps while the lane holds the elevation. The smoother
  /// otherwise takes the LiDAR steps' elevation bias up partly by pitching the whole LiDAR lane (the coupling
  /// holds z, and a common pitch leaves the steps' relative rotations alone), which also misleads the tilt
  /// estimate. Chosen on measured elevation (docs/config.md), not derived.
  double lidar_z_sigma = 0.02;
  /// The LiDAR steps' climb bias as a state of the graph while the lane holds the elevation
  /// (climbing_between_factor.hpp): the smoother then takes the LiDAR's slow apparent climb up there instead
  /// of pitching the LiDAR lane. Per metre of horizontal step: its start sigma and its random walk per
  /// sqrt(metre walked). It also lets small undetected slips pile up in the elevation (the LiDAR's steps no
  /// longer resist a slow drift of the chain): the IMU slip check (SlipDetectionConfig::imu_gate) and, for
  /// the FK odometry, its check at the feet are what catch them; docs/kinematic_lane.md has both sides.
  bool lidar_climb = true;
  double lidar_climb_sigma = 0.02;
  double lidar_climb_walk = 0.001;
  bool elevation_priors = true;
  /// An accepted loop closure re-levels the contact chain from then on (its elevation misclosure between the
  /// two keyframes is taken out of the later priors).
  bool loop_corrects_chain = true;
  double elevation_prior_sigma = 0.05;  ///< m, elevation prior on y_k from the contact-chain height
  // elevation_prior_sigma, lidar_climb_sigma, lidar_climb_walk, lidar_z_sigma and slips.imu_confirm default
  // here to the FK odometry's values; a config file gives a gait controller's odometry its own (io::useSourceElevationDefaults).
  OdometryTiltConfig tilt;
  SlipDetectionConfig slips;
  LegOdometryBufferConfig buffer;       ///< time offset, gaps, resets
};

/// What the lane did, for the run summary.
struct KinematicLaneStats {
  size_t keyframes = 0;                ///< keyframes that received kinematic factors
  size_t missing = 0;                  ///< keyframes where leg odometry was missing, stale or across a gap
  size_t steps_without_covariance = 0; ///< symmetric mode: steps weighted by the configured sigmas
  size_t tilt_samples = 0;             ///< keyframes that fed the tilt estimate
  size_t tilt_outliers = 0;
  Eigen::Vector2d tilt_rad{Eigen::Vector2d::Zero()};  ///< estimated odometry attitude bias (roll, pitch)
  double tilt_sigma_rad = 0;           ///< its sigma
  Eigen::Vector2d map_tilt_rad{Eigen::Vector2d::Zero()};  ///< the LiDAR lane's map tilt fitted beside it
  bool tilt_determined = false;        ///< the fit told the odometry's tilt from the map's (at the end)
  bool tilt_applied = false;           ///< the estimate was determined and corrects the elevation
  double tilt_applied_after_s = -1;    ///< s after the lane's first keyframe when it first did (-1: never)
  double lidar_climb = 0;              ///< the LiDAR steps' climb bias per metre at the last keyframe
  double tilt_climb_removed = 0;       ///< m, the height the tilt estimate took out of the contact chain (at the end)
  size_t loop_corrections = 0;         ///< loop closures that re-levelled the chain
  double loop_height_removed = 0;      ///< m, sum of the chain misclosures they removed
  size_t slips = 0;                    ///< steps detected as slips (height or horizontal)
  size_t imu_slips = 0;                ///< ... of which the IMU check found (a height jump against the IMU)
  double slip_height_removed = 0;      ///< m, sum of the height jumps taken out of the elevation chain
  bool active = false;                 ///< the mode asks for leg odometry and some arrived
  double path_m = 0;                   ///< m walked along the odometry between the lane's keyframes
};

/// One line for the run's warnings when the lane's elevation went uncorrected for a tilt it could not see: the
/// tilt fit never determined over a walk long enough for a controller's usual attitude error to matter (the fit
/// needs the robot to turn). Empty otherwise.
std::string untiltedElevationWarning(const KinematicLaneStats& stats, const KinematicConfig& config);

class KinematicLane {
 public:
  explicit KinematicLane(const KinematicConfig& config)
      : config_(config), legs_(config.buffer), tilt_estimator_(config.tilt) {}

  void addOdometry(const LegOdometry& odom) { legs_.add(odom); }

  /// Adds keyframe k's kinematic factors at time t. The smoother already holds x_k (its current value is the
  /// LiDAR lane's estimate) and the earlier keyframes; `registered` says whether x_k's scan was matched to the
  /// map (if not, the legs carry x_k in every axis); `lidar_step`, when the LiDAR measured the step from
  /// keyframe k-1 to k, is that step's translation in the world frame (slip detection compares with it);
  /// `pulled`: revisits are moving the LiDAR lane towards an old map, so x_k's attitude is no reference for
  /// the odometry's tilt; `chain_jump`: the odometry's height jump against the IMU since keyframe k-1
  /// (fitChainJump), when it could be fitted.
  void addKeyframe(Smoother& smoother, int k, double t, bool registered,
                   const std::optional<Eigen::Vector3d>& lidar_step = std::nullopt, bool pulled = false,
                   const std::optional<ChainJump>& chain_jump = std::nullopt);

  /// A loop closed from keyframe `from` to `to` with the relative pose T_from_to: the chain's elevation
  /// change between the two should be the loop's; what it is off by (its accumulated climb) is taken out of
  /// the elevation priors from here on, and out of those between the two in proportion to the distance
  /// walked since `from` (left there, they would hold the drift against the loop: on two laps of the factory
  /// loop with a loop every few seconds the online height swung by +-1 m).
  void loopClosed(const Smoother& smoother, int from, int to, const Pose3& T_from_to);

  KinematicLaneStats stats() const;
  /// The lane gives the LiDAR lane its elevation (parallel or symmetric, with odometry at the last keyframe).
  bool holdsElevation() const {
    return legslam::holdsElevation(config_.mode) && !nodes_.empty() &&
           nodes_.back().leg.has_value();
  }
  const LegOdometryBuffer& odometry() const { return legs_; }
  /// The last height jump the IMU check took out of the chain (a later check's window may still hold it).
  const std::optional<ChainJump>& lastChainJump() const { return last_chain_jump_; }

 private:
  struct Node {
    double t = 0;
    std::optional<Pose3> leg;  ///< interpolated T_odom_base at t, as reported
    Pose3 corrected;           ///< T_world_base of the odometry with tilt climb and slips removed
    Eigen::Vector2d walked{Eigen::Vector2d::Zero()};  ///< body-frame xy walked since the segment's alignment
    double prior_z = 0;        ///< its elevation prior before the tilt correction and the shift
    double path = 0;           ///< m walked along the chain since the segment's alignment
    std::shared_ptr<double> shift;  ///< loop corrections of its elevation prior (read by the prior at every solve)
    int segment = -1;
  };
  /// Sigmas [rot; trans] of the step between two keyframe times from the odometry's covariance growth.
  Vector6d stepSigmas(double ti, double tj);
  /// Sets node.corrected, the odometry pose in the world with the climb of its tilt and the slips so far
  /// removed; `prev` is the previous node of the same segment (nullptr at a segment's first node). Returns
  /// whether this step slipped.
  bool correct(Node& node, const Node* prev, const std::optional<Eigen::Vector3d>& lidar_step,
               const std::optional<ChainJump>& chain_jump);
  /// Takes a slip's height jump out of the elevation chain (the steps from here and every later prior).
  void removeJump(double height);

  KinematicConfig config_;
  LegOdometryBuffer legs_;
  std::vector<Node> nodes_;
  // T_world_odom (yaw + translation) and the odometry segment it was computed for.
  int aligned_segment_ = -1;
  Pose3 T_world_odom_;
  double z_correction_ = 0;  ///< m, added to the odometry's height in the steps: - (tilt climb + slip jumps)
  int last_relevelled_ = -1;  ///< newest keyframe of the last loop correction
  double slip_correction_ = 0;  ///< m, the slips' height jumps removed so far (this segment)
  std::optional<ChainJump> last_chain_jump_;  ///< the last jump the IMU check took out (lastChainJump)
  OdometryTiltEstimator tilt_estimator_;
  /// The tilt that corrects the elevation priors, read by them at every solve (zero until determined).
  std::shared_ptr<Eigen::Vector2d> applied_tilt_ = std::make_shared<Eigen::Vector2d>(Eigen::Vector2d::Zero());
  KinematicLaneStats stats_;  ///< the counters; stats() adds the tilt fit's state
};

}  // namespace legslam
