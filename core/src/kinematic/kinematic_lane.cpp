#include "legslam/core/kinematic/kinematic_lane.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "legslam/core/error.hpp"

namespace legslam {

const char* toString(FusionMode mode) {
  switch (mode) {
    case FusionMode::kOff: return "off";
    case FusionMode::kSerial: return "serial";
    case FusionMode::kParallel: return "parallel";
    case FusionMode::kSymmetric: return "symmetric";
  }
  return "?";
}

FusionMode fusionModeFromString(const std::string& s) {
  if (s == "off") return FusionMode::kOff;
  if (s == "serial") return FusionMode::kSerial;
  if (s == "parallel") return FusionMode::kParallel;
  if (s == "symmetric") return FusionMode::kSymmetric;
  throw Error("unknown mode '" + s + "': expected off, serial, parallel or symmetric");
}

Vector6d KinematicLane::stepSigmas(double ti, double tj) {
  const auto vi = legs_.varianceAt(ti), vj = legs_.varianceAt(tj);
  if (!vi || !vj || !((*vj - *vi).array() > 0.0).all()) {
    ++stats_.steps_without_covariance;
    return config_.odometry_sigmas;
  }
  const Eigen::Matrix<double, 6, 1> d = *vj - *vi;  // ROS order x y z rx ry rz
  Vector6d s;
  s << d.tail<3>().cwiseSqrt(), d.head<3>().cwiseSqrt();
  return s.cwiseMax(config_.min_step_sigmas);
}

void KinematicLane::removeJump(double height) {
  z_correction_ -= height;
  slip_correction_ -= height;
  stats_.slip_height_removed += std::abs(height);
}

bool KinematicLane::correct(Node& node, const Node* prev, const std::optional<Eigen::Vector3d>& lidar_step,
                            const std::optional<ChainJump>& chain_jump) {
  bool slipped = false;
  const Pose3 W = T_world_odom_ * *node.leg;
  if (prev) {
    const Eigen::Vector3d d = W.t - (T_world_odom_ * *prev->leg).t;  // the odometry's step, world frame
    // The step in the odometry's own body frame (its heading, not the LiDAR lane's: the two drift apart).
    const Eigen::Matrix3d R = node.leg->R();
    const Eigen::Vector3d d_body = R.transpose() * (node.leg->t - prev->leg->t);
    node.walked = prev->walked + d_body.head<2>();
    const double step = d_body.head<2>().norm();
    node.path = prev->path + step;
    stats_.path_m += step;
    // The chain measured the step through an attitude off by the tilt e (body frame), so its height gained
    // the z of R (e x d_body).
    const Eigen::Vector3d e(applied_tilt_->x(), applied_tilt_->y(), 0.0);
    const double climb = (R * e.cross(d_body)).z();
    z_correction_ -= climb;
    const SlipDetectionConfig& sc = config_.slips;
    double jump = 0.0;
    if (sc.enabled && sc.imu_gate > 0 && chain_jump && std::abs(chain_jump->height) > sc.imu_gate) {
      jump = chain_jump->height;
      removeJump(jump);
      last_chain_jump_ = chain_jump;
      slipped = true;
      ++stats_.imu_slips;
    }
    if (sc.enabled && lidar_step) {
      const double dz = (d.z() - climb - jump) - lidar_step->z();
      const double dx = lidar_step->head<2>().norm();
      // Where the IMU check ran, it decides whether the chain or the LiDAR step moved (imu_confirm).
      const bool imu_sees_it = !chain_jump || sc.imu_confirm <= 0 ||
                               (chain_jump->step_change - jump) * dz >= sc.imu_confirm * dz * dz;
      const bool z_slip = std::abs(dz) > sc.z_gate && imu_sees_it;
      const bool xy_slip = std::abs(d.head<2>().norm() - dx) > sc.xy_gate + sc.xy_fraction * dx;
      if (z_slip) removeJump(dz);
      slipped = slipped || z_slip || xy_slip;
    }
    if (slipped) ++stats_.slips;
  }
  node.corrected = Pose3(W.q, W.t + Eigen::Vector3d(0, 0, z_correction_));
  return slipped;
}

void KinematicLane::addKeyframe(Smoother& smoother, int k, double t, bool registered,
                                const std::optional<Eigen::Vector3d>& lidar_step, bool pulled,
                                const std::optional<ChainJump>& chain_jump) {
  const KinematicConfig& kc = config_;
  if (kc.mode == FusionMode::kOff) return;
  if (static_cast<int>(nodes_.size()) != k) throw Error("kinematic lane: keyframe " + std::to_string(k) +
                                                        " added out of order");
  nodes_.emplace_back();
  Node& node = nodes_.back();
  node.t = t;
  node.leg = legs_.interpolate(t);
  if (!node.leg) {
    ++stats_.missing;
    return;
  }
  node.segment = legs_.segmentAt(t);
  stats_.active = true;
  ++stats_.keyframes;
  const Node* prev = k > 0 && nodes_[k - 1].leg && nodes_[k - 1].segment == node.segment ? &nodes_[k - 1] : nullptr;
  const Pose3 x = smoother.pose(k);
  if (aligned_segment_ != node.segment) {
    // Both frames are gravity-aligned: align the odometry frame by yaw and translation only, at the first
    // keyframe of every odometry segment (the corrections restart with it).
    const double yaw = yawOf(x.q) - yawOf(node.leg->q);
    const Eigen::Quaterniond qz(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    T_world_odom_ = Pose3(qz, x.t - qz * node.leg->t);
    aligned_segment_ = node.segment;
    z_correction_ = slip_correction_ = 0;
  }
  if (kc.tilt.estimate && registered && !pulled) {
    const Eigen::Vector3d rp_leg = rpyFromRotation(node.leg->R()), rp_x = rpyFromRotation(x.R());
    tilt_estimator_.add(rp_leg.head<2>(), rp_x.head<2>(), rp_x.z(), prev ? t - prev->t : 0.0);
    // The elevation priors already in the graph read the tilt at their next solve; the steps take it from now.
    *applied_tilt_ = tilt_estimator_.applied();
    if (tilt_estimator_.significant() && stats_.tilt_applied_after_s < 0) {
      stats_.tilt_applied_after_s = t - nodes_[0].t;
    }
  }
  if (smoother.hasLidarClimb(k)) stats_.lidar_climb = smoother.lidarClimb(k);
  const bool slipped = correct(node, prev, lidar_step, chain_jump);
  const Pose3 Z = prev ? prev->corrected.inverse() * node.corrected : Pose3();
  const double inflation = slipped ? kc.slips.inflation : 1.0;
  if (kc.mode == FusionMode::kSerial) {
    if (prev) smoother.addLegOdometry(k - 1, k, Z, inflation * kc.odometry_sigmas, /*on_lidar_lane=*/true);
    return;
  }
  // A keyframe the LiDAR did not pin down (no accepted match, or too uncertain for the map) is carried by the
  // legs in every axis: the IMU alone would let its position drift quadratically.
  if (prev && !registered) smoother.addLegOdometry(k - 1, k, Z, kc.odometry_sigmas, /*on_lidar_lane=*/true);
  // Parallel lane: y_k, coupled to x_k, with leg-odometry betweens and elevation priors. The symmetric
  // mode couples all six axes and weights each step by the odometry's covariance growth.
  const bool symmetric = kc.mode == FusionMode::kSymmetric;
  const Pose3 y_guess = prev && smoother.hasKinematicNode(k - 1) ? smoother.kinematicPose(k - 1) * Z : x;
  smoother.addKinematicNode(k, y_guess, kKinematicGaugeSigmas);
  if (symmetric) smoother.addCoupling(k, CouplingFrame::kBody, kc.symmetric_coupling_sigmas);
  else smoother.addCoupling(k, kc.coupling_frame, kc.couplingSigmas());
  if (prev && smoother.hasKinematicNode(k - 1)) {
    const Vector6d sigmas = symmetric ? stepSigmas(prev->t, t) : kc.odometry_sigmas;
    smoother.addLegOdometry(k - 1, k, Z, inflation * sigmas, /*on_lidar_lane=*/false);
  }
  if (kc.elevation_priors) {
    node.prior_z = (T_world_odom_ * *node.leg).t.z() + slip_correction_;
    node.shift = std::make_shared<double>(0.0);
    smoother.addElevationPrior(k, node.prior_z, kc.elevation_prior_sigma, node.walked, applied_tilt_, node.shift);
  }
  stats_.tilt_climb_removed = applied_tilt_->x() * node.walked.y() - applied_tilt_->y() * node.walked.x();
}

KinematicLaneStats KinematicLane::stats() const {
  KinematicLaneStats s = stats_;
  if (config_.tilt.estimate && tilt_estimator_.samples() > 0) {
    s.tilt_samples = tilt_estimator_.samples();
    s.tilt_outliers = tilt_estimator_.outliers();
    s.tilt_rad = tilt_estimator_.tilt();
    s.tilt_sigma_rad = tilt_estimator_.sigma();
    s.map_tilt_rad = tilt_estimator_.mapTilt();
    s.tilt_determined = tilt_estimator_.determined();
    s.tilt_applied = tilt_estimator_.significant();
  }
  return s;
}

std::string untiltedElevationWarning(const KinematicLaneStats& stats, const KinematicConfig& config) {
  // 0.2 deg, a usual controller attitude error, climbs 0.17 m over this: more than the priors' sigma allows for.
  constexpr double kMinPath = 50.0, kUsualTiltDeg = 0.2;
  if (!holdsElevation(config.mode) || !config.elevation_priors || !config.tilt.estimate || !stats.active || stats.tilt_determined ||
      stats.path_m < kMinPath) {
    return "";
  }
  char line[400];
  std::snprintf(line, sizeof(line),
                "kinematic lane: the leg odometry's tilt was never determined over the %.0f m walked (its fit "
                "needs the robot to turn; sigma %.3f deg at the end, kinematic.tilt_max_sigma_deg %.3f): the "
                "elevation used the odometry's height uncorrected, which a %.1f deg attitude error would climb by "
                "%.2f m over that walk",
                stats.path_m, stats.tilt_sigma_rad * 180.0 / M_PI, config.tilt.max_sigma_deg, kUsualTiltDeg,
                kUsualTiltDeg * M_PI / 180.0 * stats.path_m);
  return line;
}

void KinematicLane::loopClosed(const Smoother& smoother, int from, int to, const Pose3& T_from_to) {
  if (!config_.loop_corrects_chain || from < 0 || to >= static_cast<int>(nodes_.size())) return;
  const Node &a = nodes_[from], &b = nodes_[to];
  if (!a.leg || !b.leg || a.segment != b.segment || b.segment != aligned_segment_) return;
  const auto chainZ = [&](const Node& n) {
    return n.prior_z + (n.shift ? *n.shift : 0.0) - (applied_tilt_->x() * n.walked.y() - applied_tilt_->y() * n.walked.x());
  };
  const Pose3 x_from = smoother.pose(from);
  const double loop_dz = (x_from * T_from_to).t.z() - x_from.t.z();
  const double misclosure = (chainZ(b) - chainZ(a)) - loop_dz;
  z_correction_ -= misclosure;
  slip_correction_ -= misclosure;
  // The drift grew along the way since the chain was last re-levelled (the old keyframe, or the newest of
  // the previous correction: revisits correct at every keyframe, and each would otherwise drag every prior
  // back to the old keyframe again): the priors between take their share of it, the newest all of it, and
  // the newest's step origin moves with it (the next step carries no jump).
  const int begin = last_relevelled_ > from && last_relevelled_ < to ? last_relevelled_ : from;
  const Node& start = nodes_[static_cast<size_t>(begin)];
  const double span = b.path - start.path;
  for (int j = begin + 1; j <= to; ++j) {
    Node& n = nodes_[static_cast<size_t>(j)];
    if (!n.shift || n.segment != a.segment) continue;
    *n.shift -= misclosure * (span > 0 ? std::clamp((n.path - start.path) / span, 0.0, 1.0) : 1.0);
  }
  last_relevelled_ = to;
  nodes_[static_cast<size_t>(to)].corrected.t.z() -= misclosure;
  ++stats_.loop_corrections;
  stats_.loop_height_removed += std::abs(misclosure);
}

}  // namespace legslam
