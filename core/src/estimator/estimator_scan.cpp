// Initialization, deskewing and scan registration: what one scan does before it may become a keyframe.
#include <algorithm>
#include <cmath>

#include "estimator_impl.hpp"
#include "legslam/core/lidar/deskew.hpp"
#include "legslam/core/math/fold.hpp"
#include "legslam/core/timing.hpp"

namespace legslam {

namespace {

/// Rotation taking the measured specific-force direction to world +z (gravity along -z).
Eigen::Quaterniond gravityAlignment(const Eigen::Vector3d& acc_mean) {
  return Eigen::Quaterniond::FromTwoVectors(acc_mean.normalized(), Eigen::Vector3d::UnitZ());
}

}  // namespace

double Estimator::Impl::sweepDuration(const Scan& s) {
  return fold4(
      s.points.size(), 0.f, [&](size_t i) { return s.points[i].time; },
      [](float a, float b) { return std::max(a, b); });
}

void Estimator::Impl::deskew(Scan& scan, const std::vector<double>& knots, const std::vector<Pose3>& lidar_at) {
  if (!scan.has_time) {
    ++diag.scans_without_time;
    return;
  }
  deskewScanAlongKnots(scan, knots, lidar_at);
}

std::optional<ScanResult> Estimator::Impl::initialize(Scan& scan) {
  const double sweep = sweepDuration(scan);
  Eigen::Vector3d acc_sum = Eigen::Vector3d::Zero();
  int n = 0;
  std::optional<Eigen::Quaterniond> orientation;
  for (const ImuSample& s : imu.samples()) {
    if (s.t < scan.stamp - config.imu.init_window || s.t > scan.stamp + sweep) continue;
    acc_sum += s.acc;
    ++n;
    if (s.orientation) orientation = s.orientation;
  }
  if (n == 0) {
    ++diag.scans_waiting_for_imu;
    return std::nullopt;
  }
  ImuBias b0;
  double gyro_bias_sigma = config.imu.bias_prior_gyro_sigma;
  Eigen::Vector3d acc_mean = acc_sum / n;
  // A standstill of half a second or more: gravity from all of it, and the gyro bias is its mean rate.
  if (config.imu.standstill_init_max > 0.0 && standstill.samples > 0 && standstill.duration() >= 0.5) {
    acc_mean = standstill.mean_acc;
    b0.gyro = standstill.mean_gyro;
    gyro_bias_sigma = std::min(gyro_bias_sigma, 2.0 * config.imu.noise.gyro_noise / std::sqrt(standstill.duration()));
    diag.standstill_init_s = standstill.duration();
  }
  Eigen::Quaterniond q_world_imu = gravityAlignment(acc_mean);
  if (config.imu.use_orientation && orientation) {
    // Roll and pitch from the AHRS, yaw from gravity alignment's convention (zero).
    const Eigen::Vector3d up_in_imu = orientation->conjugate() * Eigen::Vector3d::UnitZ();
    q_world_imu = Eigen::Quaterniond::FromTwoVectors(up_in_imu, Eigen::Vector3d::UnitZ());
  }
  const Pose3 x0 = Pose3(q_world_imu, Eigen::Vector3d::Zero()) * T_imu_base;
  const Pose3 x0_level(x0.q, Eigen::Vector3d::Zero());
  const int k = smoother.addKeyframe(scan.stamp, x0_level, Eigen::Vector3d::Zero(), b0);
  smoother.addPosePrior(k, x0_level, (Vector6d() << 0.02, 0.02, 1e-3, 1e-3, 1e-3, 1e-3).finished());
  smoother.addVelocityPrior(k, Eigen::Vector3d::Zero(), 0.5);
  smoother.addBiasPrior(k, b0, config.imu.bias_prior_acc_sigma, gyro_bias_sigma);

  ImuState s0{x0_level * T_base_imu, Eigen::Vector3d::Zero()};
  deskewWithImu(scan, s0, scan.stamp, b0);
  Keyframe kf;
  kf.t = scan.stamp;
  kf.features = extractor.extract(scan);
  kf.cloud = mapCloud(scan);
  keyframes.push_back(std::move(kf));
  path_length.push_back(0.0);
  lane.addKeyframe(smoother, k, keyframes[k].t, keyframes[k].registered);
  initialized = true;
  map_dirty = true;
  last_pose = registered_pose = x0_level;
  last_t = registered_t = scan.stamp;
  registered_keyframe = k;
  ScanResult r;
  r.t = scan.stamp;
  r.T_world_base = r.predicted = r.match_pose = x0_level;
  r.keyframe = true;
  r.matched = true;
  return r;
}

ImuState Estimator::Impl::deskewWithImu(Scan& scan, const ImuState& s0, double t0, const ImuBias& b) {
  const double sweep = sweepDuration(scan);
  constexpr int kKnots = 8;
  std::vector<double> knots(kKnots + 1), times(kKnots + 1);
  for (int i = 0; i <= kKnots; ++i) {
    knots[i] = sweep * i / kKnots;
    times[i] = scan.stamp + knots[i];
  }
  const std::vector<ImuState> states =
      propagateImu(imu, s0, t0, times, b.acc, b.gyro, config.imu.noise.gravity);
  std::vector<Pose3> lidar_at;
  lidar_at.reserve(states.size());
  for (const ImuState& s : states) lidar_at.push_back(s.pose * T_imu_lidar);
  if (sweep > 0) deskew(scan, knots, lidar_at);
  else if (!scan.has_time) ++diag.scans_without_time;
  return states.front();
}

std::optional<ScanResult> Estimator::Impl::process(Scan scan) {
  const auto start = Clock::now();
  if (scan.points.empty()) {
    diag.warnings.push_back("empty scan at t=" + std::to_string(scan.stamp) + " skipped");
    return std::nullopt;
  }
  if (initialized && scan.stamp <= last_t) {
    diag.warnings.push_back("scan at t=" + std::to_string(scan.stamp) + " not after the previous one: skipped");
    return std::nullopt;
  }
  if (extractor.method() == FeatureMethod::kPoints) thinScan(scan, config.features.max_points);
  prepareRings(scan);
  ++diag.scans;
  if (!initialized) {
    auto r = initialize(scan);
    if (!r) {
      --diag.scans;
      return r;
    }
    r->process_ms = msSince(start);
    recordScan(*r);
    return r;
  }
  const int K = smoother.numKeyframes() - 1;
  const double tK = smoother.time(K);
  const Pose3 xK = smoother.pose(K);
  const ImuBias bK = smoother.bias(K);
  const ImuState sK{xK * T_base_imu, smoother.velocity(K)};

  // IMU prediction at the previous scan and at this one: the increment seeds scan matching.
  const std::vector<ImuState> pred =
      propagateImu(imu, sK, tK, {last_t, scan.stamp}, bK.acc, bK.gyro, config.imu.noise.gravity);
  const Pose3 pred_prev = pred[0].pose * T_imu_base, pred_now = pred[1].pose * T_imu_base;
  const Pose3 guess = last_pose * (pred_prev.inverse() * pred_now);
  // Deskew relative to the IMU's motion during the sweep (only its relative motion matters).
  auto t0 = Clock::now();
  deskewWithImu(scan, pred[1], scan.stamp, bK);
  diag.deskew_ms += msSince(t0);
  if (map_dirty) {
    t0 = Clock::now();
    rebuildLocalMap();
    diag.local_map_ms += msSince(t0);
  }
  t0 = Clock::now();
  const FeatureCloud features = extractor.extract(scan);
  diag.features_ms += msSince(t0);
  t0 = Clock::now();
  const LidarOdometryConfig& lo = config.lidar_odometry;
  const bool with_prior = lo.tracking.imu_prior;
  const Pose3 guess_lidar = guess * T_base_lidar;
  const MatchPrior prior = tracker.predict(last_pose * T_base_lidar, guess_lidar, scan.stamp - last_t,
                                           imu.uncoveredTime(last_t, scan.stamp, config.imu.max_gap));
  MatchResult m = matcher.match(features, submap.map(), guess_lidar, with_prior ? &prior : nullptr);
  double innovation = m.ok ? tracker.innovation(guess_lidar, m.pose) : 0.0;
  if (with_prior && m.ok && innovation > lo.tracking.max_innovation) {
    // The scan disagrees with the prediction beyond its covariance: the prediction was off (an IMU gap, a
    // velocity gone wrong). Match again with a prior that fits what was seen, and let the scan decide.
    ++diag.prediction_conflicts;
    const MatchPrior weaker = tracker.distrustPrediction(innovation);
    m = matcher.match(features, submap.map(), guess_lidar, &weaker);
    innovation = m.ok ? tracker.innovation(guess_lidar, m.pose) : 0.0;
  }
  diag.matching_ms += msSince(t0);
  Pose3 pose = guess;
  bool accepted = false;
  // With the prior a weakly constrained direction stays near the prediction; without it, it is frozen there
  // and too many frozen directions leave too little of the match.
  const bool usable = m.ok && (with_prior || m.degenerate_count <= lo.max_degenerate_directions);
  if (usable) {
    const Pose3 matched = m.pose * T_lidar_base;
    const double correction = (matched.t - guess.t).norm();
    const double dt = std::max(1e-3, scan.stamp - registered_t);
    const double speed = (matched.t - registered_pose.t).norm() / dt;
    if (correction <= lo.max_correction && speed <= lo.max_speed) {
      pose = matched;
      accepted = true;
    } else {
      ++diag.rejected_matches;
    }
  } else {
    ++diag.failed_matches;
  }
  if (m.degenerate) ++diag.degenerate_scans;
  tracker.update(accepted ? &m : nullptr);
  // A keyframe joins the map when its pose was registered, and (with the prior) pinned down well enough: one
  // mostly carried by the prediction after a stretch without matches would smear its features.
  const bool well_localized = accepted && (!with_prior || tracker.wellLocalized());
  if (accepted) {
    unregistered_since.reset();
    lost = false;
  } else {
    if (!unregistered_since) unregistered_since = scan.stamp;
    if (!lost && scan.stamp - *unregistered_since >= lo.tracking.lost_after_s - 1e-9) {
      lost = true;
      ++diag.divergence_episodes;
    }
  }

  ScanResult r;
  r.t = scan.stamp;
  r.matched = accepted;
  r.degenerate = m.degenerate;
  r.degenerate_directions = m.degenerate_count;
  r.edge_matches = m.edge_matches;
  r.plane_matches = m.plane_matches;
  r.correction_m = m.ok ? ((m.pose * T_lidar_base).t - guess.t).norm() : 0.0;
  r.predicted = guess;
  r.match_pose = m.ok ? m.pose * T_lidar_base : guess;
  r.eigenvalues = m.eigenvalues;
  r.edge_features = static_cast<int>(features.edges.size());
  r.plane_features = static_cast<int>(features.planes.size());
  r.match_rmse = m.rmse;
  r.sigma_rot = tracker.sigmaRot();
  r.sigma_trans = tracker.sigmaTrans();
  r.innovation = innovation;
  const double moved = (pose.t - xK.t).norm();
  const double turned = so3::log(xK.q.conjugate() * pose.q).norm();
  const bool keyframe = moved >= config.keyframes.distance || turned >= config.keyframes.angle ||
                        scan.stamp - tK >= config.keyframes.max_interval;
  if (keyframe) {
    pose = addKeyframe(scan, features, pose, pred[1].velocity, m, accepted, well_localized);
    r.keyframe = true;
  }
  last_pose = pose;
  last_t = scan.stamp;
  if (accepted) {
    registered_t = scan.stamp;
    registered_pose = pose;
  }
  r.T_world_base = pose;
  r.process_ms = msSince(start);
  recordScan(r);
  return r;
}
}  // namespace legslam
