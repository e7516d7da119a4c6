#pragma once
// Estimator::Impl: the state of one run and the steps that change it. Its methods live by stage:
// estimator.cpp (the public API, scheduling, the map), estimator_scan.cpp (initialization, deskewing, scan
// registration), estimator_keyframe.cpp (a new keyframe's factors, the kinematic lane, loops and revisits).
// Internal to the core library.

#include <deque>
#include <optional>
#include <vector>

#include "legslam/core/backend/smoother.hpp"
#include "legslam/core/estimator/estimator.hpp"
#include "legslam/core/estimator/gnss_anchor.hpp"
#include "legslam/core/estimator/imu_buffer.hpp"
#include "legslam/core/estimator/imu_standstill.hpp"
#include "legslam/core/estimator/keyframe_submap.hpp"
#include "legslam/core/estimator/lidar_tracker.hpp"
#include "legslam/core/estimator/loop_closer.hpp"
#include "legslam/core/estimator/revisit_closer.hpp"
#include "legslam/core/kinematic/kinematic_lane.hpp"
#include "legslam/core/lidar/feature_extractor.hpp"
#include "legslam/core/lidar/scan_matcher.hpp"

namespace legslam {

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
  static double sweepDuration(const Scan& s);
  std::vector<ScanResult> drain(bool force);
  /// Before the first scan is processed: whether the IMU's standstill around it is over (or off, or too long to
  /// wait for), so that initialize() can use all of it. Keeps the answer in `standstill`.
  bool standstillKnown();
  void prepareRings(Scan& scan) const;
  /// Full deskewed cloud downsampled for the saved map (lidar frame).
  std::vector<Eigen::Vector4f> mapCloud(const Scan& scan) const;
  void rebuildLocalMap();
  /// Releases the clouds of old keyframes where later passes of the same place hold theirs (memory bounded by
  /// the map on long runs). After the submap's rebuild: what it uses now stays.
  void retireKeyframes(const std::vector<SubmapKeyframe>& kfs);
  /// Deskews the scan with the IMU-propagated lidar poses `lidar_at` (T_world_lidar at stamp + knot times).
  void deskew(Scan& scan, const std::vector<double>& knots, const std::vector<Pose3>& lidar_at);
  std::optional<ScanResult> initialize(Scan& scan);
  /// Deskews with IMU propagation from state s0 (valid at t0 <= scan.stamp); returns T_world_base at stamp.
  ImuState deskewWithImu(Scan& scan, const ImuState& s0, double t0, const ImuBias& b);
  /// The leg odometry's height jump against the IMU's vertical motion before time t, where keyframe K is the
  /// newest (kinematic slip check). The window starts kOverlap before K's time (the IMU propagated from
  /// keyframe K-1's state), so that a jump across K's time is seen whole; the jump is placed after K's time
  /// less kJumpMargin (earlier ones were the previous check's) and kJumpMargin before t at the latest (later
  /// ones are the next check's). The jump the previous check took out is taken out of the odometry first. A
  /// window of two whole keyframe intervals was tried: the chain's own errors then passed the gate 26 times on
  /// the factory loop instead of 3. Sampled every 10 ms; nullopt when the check is off or
  /// the odometry does not cover the window in one segment.
  std::optional<ChainJump> chainJumpBefore(int K, double t) const;
  /// One scan after initialization: deskewed, registered to the submap, accepted or not; a keyframe when it
  /// moved, turned or waited enough (addKeyframe).
  std::optional<ScanResult> process(Scan scan);
  /// The scan at `pose` (its match `m`, accepted or not) becomes keyframe k = K + 1: IMU, LiDAR and kinematic
  /// factors, GNSS, a loop or revisits, the window solve. Returns the keyframe's solved pose.
  Pose3 addKeyframe(const Scan& scan, const FeatureCloud& features, const Pose3& pose, const Eigen::Vector3d& velocity,
                    const MatchResult& m, bool accepted, bool well_localized);
  /// Keyframes 0..k as loop closure and revisits see them.
  std::vector<LoopKeyframe> loopKeyframes(int k) const;
  void recordScan(const ScanResult& r);
};

}  // namespace legslam
