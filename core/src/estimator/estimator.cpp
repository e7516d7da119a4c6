// The estimator's public API, the scan queue and the keyframe map (Estimator::Impl in estimator_impl.hpp).
#include "legslam/core/estimator/estimator.hpp"

#include <algorithm>
#include <cmath>

#include "estimator_impl.hpp"
#include "legslam/core/estimator/keyframe_retirement.hpp"
#include "legslam/core/lidar/voxel_grid.hpp"

namespace legslam {

std::vector<ScanResult> Estimator::Impl::drain(bool force) {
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

bool Estimator::Impl::standstillKnown() {
  const double max_wait = config.imu.standstill_init_max;
  if (max_wait <= 0.0) return true;
  const double t0 = pending.front().stamp - config.imu.init_window;
  standstill = findStandstill(imu.samples(), t0, config.imu.noise);
  // Known once motion shows (from the first block on: no standstill), or after waiting max_wait.
  return standstill.moved || imu.newestTime() - pending.front().stamp >= max_wait;
}

void Estimator::Impl::prepareRings(Scan& scan) const {
  if (scan.has_ring || extractor.method() == FeatureMethod::kPoints) return;  // no rings: none needed
  for (LidarPoint& p : scan.points) p.ring = ringFromElevation(config.lidar, p.x, p.y, p.z);
}

std::vector<Eigen::Vector4f> Estimator::Impl::mapCloud(const Scan& scan) const {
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

void Estimator::Impl::rebuildLocalMap() {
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

void Estimator::Impl::retireKeyframes(const std::vector<SubmapKeyframe>& kfs) {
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

std::vector<LoopKeyframe> Estimator::Impl::loopKeyframes(int k) const {
  std::vector<LoopKeyframe> kfs;
  kfs.reserve(keyframes.size());
  for (int i = 0; i <= k; ++i) {
    kfs.push_back({keyframes[i].t, smoother.pose(i), path_length[i], keyframes[i].featuresOrNull()});
  }
  return kfs;
}

void Estimator::Impl::recordScan(const ScanResult& r) {
  const int k = smoother.numKeyframes() - 1;
  scans.push_back({r.t, r.T_world_base, k, smoother.pose(k).inverse() * r.T_world_base});
  results.push_back(r);
  diag.scan_ms.push_back(r.process_ms);
}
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
