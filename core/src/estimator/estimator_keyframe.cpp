// A new keyframe: its IMU and LiDAR factors, the kinematic lane's (with the slip check against the IMU), GNSS,
// a loop closure or revisits, and the window solve.
#include <algorithm>
#include <cmath>
#include <memory>

#include "estimator_impl.hpp"
#include "legslam/core/timing.hpp"

namespace legslam {

Pose3 Estimator::Impl::addKeyframe(const Scan& scan, const FeatureCloud& features, const Pose3& pose,
                                   const Eigen::Vector3d& velocity, const MatchResult& m, bool accepted,
                                   bool well_localized) {
  const int K = smoother.numKeyframes() - 1;
  const double tK = smoother.time(K);
  const ImuBias bK = smoother.bias(K);
  const double moved = (pose.t - smoother.pose(K).t).norm();
  const LidarOdometryConfig& lo = config.lidar_odometry;
  const bool with_prior = lo.tracking.imu_prior;
  const auto backend_start = Clock::now();
  auto preint = std::make_shared<ImuPreintegration>(config.imu.noise, bK);
  // A sample held across a gap did not measure the motion there: its piece gets gap_noise_scale times the
  // noise, so that the IMU factor does not claim to know what happened.
  imu.forEachInterval(tK, scan.stamp, [&](const Eigen::Vector3d& a, const Eigen::Vector3d& g, double dt) {
    preint->integrate(a, g, dt, dt > config.imu.max_gap ? config.imu.gap_noise_scale : 1.0);
  });
  if (imu.maxGap(tK, scan.stamp) > config.imu.max_gap) ++diag.imu_gaps;
  const int k = smoother.addKeyframe(scan.stamp, pose, velocity, bK);
  // While the legs hold the elevation, the LiDAR steps' slow climb bias is a state (kinematic.lidar_climb).
  const KinematicConfig& kc = config.kinematic;
  const bool legs_hold_z = lane.holdsElevation();
  const bool climbing = kc.lidar_climb && legs_hold_z;
  if (climbing) {
    smoother.addLidarClimb(k, kc.lidar_climb_sigma, kc.lidar_climb_walk * std::sqrt(std::max(moved, 0.01)));
  }
  std::optional<Eigen::Vector3d> lidar_step;  // the LiDAR-measured step from keyframe K, world frame
  if (accepted) {
    const int from = registered_keyframe;  // K itself unless K's scan was not matched
    const Pose3 Z = smoother.pose(from).inverse() * pose;
    const double climb = climbing ? smoother.lidarClimb(k) * Z.t.head<2>().norm() : 0.0;
    // After revisit factors on K the window moved towards the old map and the older submap keyframes did
    // not, so this step holds part of that move and says nothing about a foot slip.
    if (from == K && !revisits.pulled(K)) lidar_step = smoother.pose(from).R() * (Z.t - Eigen::Vector3d(0, 0, climb));
    // Where the legs hold the elevation, the LiDAR step's z gets a looser floor (kinematic.lidar_z_sigma): its
    // bias is otherwise taken up partly by pitching the whole lane (the coupling holds z, and a common pitch
    // leaves the relative rotations alone).
    const bool weighted = with_prior && lo.tracking.information_weighted;
    Vector6d sigmas = lo.sigmas;
    if (!weighted && m.degenerate) sigmas *= lo.degenerate_inflation;
    if (legs_hold_z) sigmas(5) = std::hypot(sigmas(5), kc.lidar_z_sigma);
    // Weakly observed directions get loose factors: the match's own covariance on top of the sigmas.
    const Matrix6d S = weighted ? tracker.factorSqrtInformation(m, T_lidar_base, sigmas)
                                : Matrix6d(sigmas.cwiseInverse().asDiagonal());
    if (climbing) smoother.addClimbingLidarOdometry(from, k, Z, S);
    else smoother.addLidarOdometry(from, k, Z, S);
    registered_keyframe = k;
  }
  smoother.addImu(K, k, preint, T_base_imu);
  Keyframe kf;
  kf.t = scan.stamp;
  kf.registered = well_localized;
  kf.features = features;
  kf.cloud = mapCloud(scan);
  keyframes.push_back(std::move(kf));
  path_length.push_back(path_length.back() + moved);
  lane.addKeyframe(smoother, k, keyframes[k].t, keyframes[k].registered, lidar_step, revisits.pulled(K),
                   chainJumpBefore(K, scan.stamp));
  gnss.addKeyframe(smoother, k, keyframes[k].t, path_length, diag);
  const bool loop_due = loops.due(keyframes[k].t);
  const std::vector<LoopKeyframe> loop_keyframes =
      loop_due || config.revisit.enabled ? loopKeyframes(k) : std::vector<LoopKeyframe>{};
  if (loop_due && loops.tryClose(smoother, loop_keyframes, diag)) {
    lane.loopClosed(smoother, loops.lastAccepted().candidate, k, loops.lastAccepted().T_candidate_newest);
    smoother.optimizeAll(config.smoother.full_iterations);  // spread the correction over the whole loop
  } else {
    // A revisit pulls the window towards the old map; the final solve spreads it over the path between.
    const std::vector<Revisit> revisited = revisits.tryAt(smoother, loop_keyframes, diag);
    if (!revisited.empty()) lane.loopClosed(smoother, revisited.back().from, k, revisited.back().T_from_to);
    smoother.optimizeWindow();
    if (smoother.fullSolveDue()) smoother.optimizeAll(config.smoother.full_iterations);
  }
  tracker.poseMoved(adjoint(T_lidar_base) * Pose3::log(pose.inverse() * smoother.pose(k)));
  map_dirty = true;
  imu.dropBefore(tK - 1.0);
  diag.backend_ms.push_back(msSince(backend_start));
  diag.total_backend_ms += diag.backend_ms.back();
  return smoother.pose(k);
}

std::optional<ChainJump> Estimator::Impl::chainJumpBefore(int K, double t) const {
  const KinematicConfig& kc = config.kinematic;
  if (kc.mode == FusionMode::kOff || !kc.slips.enabled || kc.slips.imu_gate <= 0) return std::nullopt;
  const LegOdometryBuffer& legs = lane.odometry();
  const double tK = smoother.time(K);
  const int segment = legs.segmentAt(t);
  if (!(t > tK) || segment < 0 || legs.segmentAt(tK) != segment) return std::nullopt;
  const int first = K > 0 && legs.segmentAt(smoother.time(K - 1)) == segment ? K - 1 : K;
  constexpr double kSpacing = 0.01, kJumpMargin = 0.1, kOverlap = 0.3;
  const double t_first = smoother.time(first), t0 = std::max(t_first, tK - kOverlap);
  const std::optional<ChainJump>& taken = lane.lastChainJump();
  std::vector<double> times, odometry_z, imu_z;
  for (int i = 0;; ++i) {
    const double ti = std::min(t0 + i * kSpacing, t);
    const std::optional<Pose3> leg = legs.interpolate(ti);
    if (!leg) return std::nullopt;
    times.push_back(ti);
    odometry_z.push_back(leg->t.z() - (taken && taken->time > t0 && ti >= taken->time ? taken->height : 0.0));
    if (ti >= t) break;
  }
  const ImuState s0{smoother.pose(first) * T_base_imu, smoother.velocity(first)};
  const ImuBias b0 = smoother.bias(first);
  for (const ImuState& s : propagateImu(imu, s0, t_first, times, b0.acc, b0.gyro, config.imu.noise.gravity)) {
    imu_z.push_back((s.pose * T_imu_base).t.z());
  }
  std::optional<ChainJump> jump = fitChainJump(times, odometry_z, imu_z, first == K ? t0 : tK - kJumpMargin, kJumpMargin);
  if (jump) {
    const size_t at_K = static_cast<size_t>(std::lower_bound(times.begin(), times.end(), tK) - times.begin());
    const auto difference = [&](size_t i) { return odometry_z[i] - imu_z[i]; };
    jump->step_change = difference(times.size() - 1) - difference(std::min(at_K, times.size() - 1));
  }
  return jump;
}
}  // namespace legslam
