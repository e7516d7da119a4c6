#include "legslam/core/estimator/estimator.hpp"

#include <algorithm>
#include <cmath>

#include "legslam/core/backend/smoother.hpp"
#include "legslam/core/error.hpp"
#include "legslam/core/estimator/imu_buffer.hpp"
#include "legslam/core/estimator/gnss_anchor.hpp"
#include "legslam/core/estimator/imu_standstill.hpp"
#include "legslam/core/estimator/keyframe_submap.hpp"
#include "legslam/core/estimator/loop_closer.hpp"
#include "legslam/core/estimator/revisit_closer.hpp"
#include "legslam/core/kinematic/kinematic_lane.hpp"
#include "legslam/core/lidar/deskew.hpp"
#include "legslam/core/lidar/voxel_grid.hpp"
#include "legslam/core/math/fold.hpp"
#include "legslam/core/timing.hpp"

namespace legslam {

namespace {


/// Rotation taking the measured specific-force direction to world +z (gravity along -z).
Eigen::Quaterniond gravityAlignment(const Eigen::Vector3d& acc_mean) {
  return Eigen::Quaterniond::FromTwoVectors(acc_mean.normalized(), Eigen::Vector3d::UnitZ());
}

}  // namespace

struct Estimator::Impl {
  struct Keyframe {
    double t = 0;
    FeatureCloud features;              ///< lidar frame at t
    std::vector<Eigen::Vector4f> cloud;  ///< downsampled deskewed cloud, lidar frame
    bool registered = true;             ///< its scan was matched to the map (otherwise its pose is predicted)
    bool retired = false;               ///< its clouds were released (keyframe_retirement.hpp)
    const FeatureCloud* featuresOrNull() const { return retired ? nullptr : &features; }
  };
  struct ScanRecord {
    double t;
    Pose3 online;        ///< T_world_base as estimated when the scan was processed
    int keyframe;        ///< latest keyframe at that moment
    Pose3 rel;           ///< keyframe pose at that moment ^-1 * online
  };

  explicit Impl(const EstimatorConfig& c)
      : config(c),
        extractor(c.lidar, c.features),
        matcher(c.matcher),
        smoother(c.smoother),
        loops(c),
        revisits(c),
        gnss(c.gnss, c.extrinsics.base_gnss),
        lane(c.kinematic),
        T_base_imu(c.extrinsics.base_imu),
        T_imu_base(c.extrinsics.base_imu.inverse()),
        T_base_lidar(c.extrinsics.base_lidar),
        T_lidar_base(c.extrinsics.base_lidar.inverse()),
        T_imu_lidar(c.extrinsics.base_imu.inverse() * c.extrinsics.base_lidar),
        submap(c.map, c.matcher, c.extrinsics.base_lidar),
        tracker(c.lidar_odometry.tracking) {}

  EstimatorConfig config;
  FeatureExtractor extractor;
  ScanMatcher matcher;
  Smoother smoother;
  LoopCloser loops;
  RevisitCloser revisits;
  std::vector<double> path_length;  ///< m travelled up to each keyframe (LiDAR lane estimate at creation)
  GnssAnchor gnss;  ///< GNSS fixes as factors, the ENU frame's alignment
  ImuBuffer imu;
  KinematicLane lane;  ///< the kinematic lane: y_k, coupling, leg odometry, elevation priors
  Pose3 T_base_imu, T_imu_base, T_base_lidar, T_lidar_base, T_imu_lidar;

  std::deque<Scan> pending;
  std::deque<double> pending_end;  // each pending scan's sweep end (stamp + sweepDuration), found once
  std::vector<Keyframe> keyframes;
  std::vector<ScanRecord> scans;
  std::vector<ScanResult> results;
  KeyframeSubmap submap;  ///< what the scans are matched against
  bool map_dirty = true;
  bool initialized = false;
  bool finished = false;
  double last_t = 0;
  Pose3 last_pose;  ///< T_world_base of the last processed scan
  LidarTracker tracker;
  ImuStandstill standstill;  ///< the IMU at rest around the first scan (initialization)
  // The LiDAR lane is lost: no match accepted for tracking.lost_after_s; since when nothing was accepted.
  bool lost = false;
  std::optional<double> unregistered_since;
  // The last scan and keyframe registered to the map (accepted match). After scans that could not be matched
  // (an occluded or feature-poor stretch), the speed guard measures from the last registered scan, and the
  // LiDAR factor of the next registered keyframe links it to the last registered keyframe: the keyframes in
  // between hold only IMU (and kinematic) factors, their poses were predicted, not measured.
  double registered_t = 0;
  Pose3 registered_pose;
  int registered_keyframe = -1;
  EstimatorDiagnostics diag;

  // The latest point time.
  static double sweepDuration(const Scan& s) {
    return fold4(
        s.points.size(), 0.f, [&](size_t i) { return s.points[i].time; },
        [](float a, float b) { return std::max(a, b); });
  }

  std::vector<ScanResult> drain(bool force) {
    std::vector<ScanResult> out;
    while (!pending.empty() && (force || imu.newestTime() >= pending_end.front())) {
      if (!initialized && !force && !standstillKnown()) break;  // the robot stands still: wait for it to walk
      Scan s = std::move(pending.front());
      pending.pop_front();
      pending_end.pop_front();
      if (auto r = process(std::move(s))) out.push_back(*r);
    }
    return out;
  }

  /// Before the first scan is processed: whether the IMU's standstill around it is over (or off, or too long to
  /// wait for), so that initialize() can use all of it. Keeps the answer in `standstill`.
  bool standstillKnown() {
    const double max_wait = config.imu.standstill_init_max;
    if (max_wait <= 0.0) return true;
    const double t0 = pending.front().stamp - config.imu.init_window;
    standstill = findStandstill(imu.samples(), t0, config.imu.noise);
    // Known once motion shows (from the first block on: no standstill), or after waiting max_wait.
    return standstill.moved || imu.newestTime() - pending.front().stamp >= max_wait;
  }

  void prepareRings(Scan& scan) const {
    if (scan.has_ring || extractor.method() == FeatureMethod::kPoints) return;  // no rings: none needed
    for (LidarPoint& p : scan.points) p.ring = ringFromElevation(config.lidar, p.x, p.y, p.z);
  }

  /// Full deskewed cloud downsampled for the saved map (lidar frame).
  std::vector<Eigen::Vector4f> mapCloud(const Scan& scan) const {
    std::vector<Eigen::Vector4f> pts;
    pts.reserve(scan.points.size());
    const float rmin = static_cast<float>(config.lidar.min_range), rmax = static_cast<float>(config.lidar.max_range);
    for (const LidarPoint& p : scan.points) {
      const float r = std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
      if (r < rmin || r > rmax) continue;
      pts.emplace_back(p.x, p.y, p.z, p.intensity);
    }
    return voxelDownsample(pts, config.map.map_leaf);
  }

  void rebuildLocalMap() {
    std::vector<SubmapKeyframe> kfs;
    kfs.reserve(keyframes.size());
    for (size_t i = 0; i < keyframes.size(); ++i) {
      kfs.push_back({keyframes[i].t, smoother.pose(static_cast<int>(i)), keyframes[i].registered,
                     keyframes[i].featuresOrNull()});
    }
    submap.rebuild(kfs, last_pose.t);
    map_dirty = false;
    retireKeyframes(kfs);
  }

  /// Releases the clouds of old keyframes where later passes of the same place hold theirs (memory bounded by
  /// the map on long runs). After the submap's rebuild: what it uses now stays.
  void retireKeyframes(const std::vector<SubmapKeyframe>& kfs) {
    const RetirementConfig& rc = config.map.retirement;
    if (rc.settle_time <= 0.0) return;
    std::vector<RetirementCandidate> candidates;
    candidates.reserve(kfs.size());
    for (size_t i = 0; i < kfs.size(); ++i) {
      const bool in_use = submap.uses(static_cast<int>(i));
      candidates.push_back({kfs[i].t, kfs[i].T_world_base.t, !keyframes[i].retired, in_use});
    }
    for (int i : keyframesToRetire(candidates, rc, config.map.keyframe_density)) {
      Keyframe& kf = keyframes[static_cast<size_t>(i)];
      kf.features = FeatureCloud{};
      std::vector<Eigen::Vector4f>().swap(kf.cloud);
      kf.retired = true;
      ++diag.keyframes_retired;
    }
  }

  /// Deskews the scan with the IMU-propagated lidar poses `lidar_at` (T_world_lidar at stamp + knot times).
  void deskew(Scan& scan, const std::vector<double>& knots, const std::vector<Pose3>& lidar_at) {
    if (!scan.has_time) {
      ++diag.scans_without_time;
      return;
    }
    deskewScanAlongKnots(scan, knots, lidar_at);
  }

  std::optional<ScanResult> initialize(Scan& scan) {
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

  /// Deskews with IMU propagation from state s0 (valid at t0 <= scan.stamp); returns T_world_base at stamp.
  ImuState deskewWithImu(Scan& scan, const ImuState& s0, double t0, const ImuBias& b) {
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

  /// The leg odometry's height jump against the IMU's vertical motion before time t, where keyframe K is the
  /// newest (kinematic slip check). The window starts kOverlap before K's time (the IMU propagated from
  /// keyframe K-1's state), so that a jump across K's time is seen whole; the jump is placed after K's time
  /// less kJumpMargin (earlier ones were the previous check's) and kJumpMargin before t at the latest (later
  /// ones are the next check's). The jump the previous check took out is taken out of the odometry first. A
  /// window of two whole keyframe intervals was tried: the chain's own errors then passed the gate 26 times on
  /// the factory loop instead of 3. Sampled every 10 ms; nullopt when the check is off or
  /// the odometry does not cover the window in one segment.
  std::optional<ChainJump> chainJumpBefore(int K, double t) const {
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
    return fitChainJump(times, odometry_z, imu_z, first == K ? t0 : tK - kJumpMargin, kJumpMargin);
  }

  std::optional<ScanResult> process(Scan scan) {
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
      const auto backend_start = Clock::now();
      auto preint = std::make_shared<ImuPreintegration>(config.imu.noise, bK);
      // A sample held across a gap did not measure the motion there: its piece gets gap_noise_scale times the
      // noise, so that the IMU factor does not claim to know what happened.
      imu.forEachInterval(tK, scan.stamp, [&](const Eigen::Vector3d& a, const Eigen::Vector3d& g, double dt) {
        preint->integrate(a, g, dt, dt > config.imu.max_gap ? config.imu.gap_noise_scale : 1.0);
      });
      if (imu.maxGap(tK, scan.stamp) > config.imu.max_gap) ++diag.imu_gaps;
      const int k = smoother.addKeyframe(scan.stamp, pose, pred[1].velocity, bK);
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
      path_length.push_back(path_length.back() + (pose.t - xK.t).norm());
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
      pose = smoother.pose(k);
      map_dirty = true;
      imu.dropBefore(tK - 1.0);
      diag.backend_ms.push_back(msSince(backend_start));
      diag.total_backend_ms += diag.backend_ms.back();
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

  /// Keyframes 0..k as loop closure and revisits see them.
  std::vector<LoopKeyframe> loopKeyframes(int k) const {
    std::vector<LoopKeyframe> kfs;
    kfs.reserve(keyframes.size());
    for (int i = 0; i <= k; ++i) {
      kfs.push_back({keyframes[i].t, smoother.pose(i), path_length[i], keyframes[i].featuresOrNull()});
    }
    return kfs;
  }

  void recordScan(const ScanResult& r) {
    const int k = smoother.numKeyframes() - 1;
    scans.push_back({r.t, r.T_world_base, k, smoother.pose(k).inverse() * r.T_world_base});
    results.push_back(r);
    diag.scan_ms.push_back(r.process_ms);
  }
};

EstimatorConfig withResolvedFrontEnd(EstimatorConfig c) {
  c.features.method = FeatureExtractor(c.lidar, c.features).method();
  if (c.features.method == FeatureMethod::kPoints) c.matcher.min_edges = 0;
  return c;
}

Estimator::Estimator(const EstimatorConfig& config) : impl_(std::make_unique<Impl>(withResolvedFrontEnd(config))) {}
Estimator::~Estimator() = default;

void Estimator::addImu(const ImuSample& sample) { impl_->imu.add(sample); }

void Estimator::addLegOdometry(const LegOdometry& odom) { impl_->lane.addOdometry(odom); }

ImuBias Estimator::currentBias() const {
  const int n = impl_->smoother.numKeyframes();
  return n > 0 ? impl_->smoother.bias(n - 1) : ImuBias();
}

void Estimator::addGnss(const GnssPosition& fix) {
  impl_->gnss.add(fix, impl_->diag);
}

std::vector<ScanResult> Estimator::addScan(Scan scan) {
  impl_->pending_end.push_back(scan.stamp + Impl::sweepDuration(scan));  // while the scan is in cache
  impl_->pending.push_back(std::move(scan));
  impl_->diag.max_pending_scans = std::max(impl_->diag.max_pending_scans, impl_->pending.size());
  return impl_->drain(false);
}

std::vector<ScanResult> Estimator::finish() {
  std::vector<ScanResult> out = impl_->drain(true);
  if (!impl_->finished && impl_->config.smoother.final_batch && impl_->smoother.numKeyframes() > 1) {
    impl_->smoother.optimizeAll();
  }
  impl_->finished = true;
  return out;
}

Trajectory Estimator::trajectory() const {
  Trajectory out;
  out.reserve(impl_->scans.size());
  for (const auto& s : impl_->scans) out.push_back({s.t, impl_->smoother.pose(s.keyframe) * s.rel});
  return out;
}

Trajectory Estimator::onlineTrajectory() const {
  Trajectory out;
  for (const auto& s : impl_->scans) out.push_back({s.t, s.online});
  return out;
}

Trajectory Estimator::keyframePoses() const {
  Trajectory out;
  for (int k = 0; k < impl_->smoother.numKeyframes(); ++k) {
    out.push_back({impl_->smoother.time(k), impl_->smoother.pose(k)});
  }
  return out;
}

Trajectory Estimator::kinematicPoses() const {
  Trajectory out;
  for (int k = 0; k < impl_->smoother.numKeyframes(); ++k) {
    if (impl_->smoother.hasKinematicNode(k)) out.push_back({impl_->smoother.time(k), impl_->smoother.kinematicPose(k)});
  }
  return out;
}

const std::vector<LoopRecord>& Estimator::loopAttempts() const { return impl_->loops.attempts(); }
const std::vector<LoopRecord>& Estimator::revisitAttempts() const { return impl_->revisits.attempts(); }

std::vector<Eigen::Vector4f> Estimator::globalMap() const { return globalMap(impl_->config.map.map_leaf); }

const std::vector<Eigen::Vector4f>& Estimator::keyframeCloud(size_t k) const { return impl_->keyframes.at(k).cloud; }

Pose3 Estimator::keyframeLidarPose(size_t k) const {
  return impl_->smoother.pose(static_cast<int>(k)) * impl_->T_base_lidar;
}

std::vector<Eigen::Vector4f> Estimator::globalMap(double leaf) const {
  std::vector<Eigen::Vector4f> all;
  for (size_t k = 0; k < impl_->keyframes.size(); ++k) {
    const Pose3 T = impl_->smoother.pose(static_cast<int>(k)) * impl_->T_base_lidar;
    const Eigen::Matrix3f R = T.R().cast<float>();
    const Eigen::Vector3f t = T.t.cast<float>();
    for (const Eigen::Vector4f& p : impl_->keyframes[k].cloud) {
      const Eigen::Vector3f w = R * p.head<3>() + t;
      all.emplace_back(w.x(), w.y(), w.z(), p.w());
    }
  }
  return voxelDownsample(all, leaf);
}

const EstimatorDiagnostics& Estimator::diagnostics() const {
  EstimatorDiagnostics& d = impl_->diag;
  d.keyframes = static_cast<size_t>(impl_->smoother.numKeyframes());
  d.factors = impl_->smoother.numFactors();
  d.imu_out_of_order = impl_->imu.outOfOrder();
  d.kinematic = impl_->lane.stats();
  d.leg_odometry_resets = impl_->lane.odometry().resets();
  d.leg_odometry_out_of_order = impl_->lane.odometry().outOfOrder();
  d.lost = impl_->lost;
  return d;
}

const std::vector<ScanResult>& Estimator::scanResults() const { return impl_->results; }

const EstimatorConfig& Estimator::config() const { return impl_->config; }

}  // namespace legslam
