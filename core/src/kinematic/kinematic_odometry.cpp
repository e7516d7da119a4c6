#include "legslam/core/kinematic/kinematic_odometry.hpp"

#include <algorithm>
#include <cmath>

#include "legslam/core/error.hpp"
#include "legslam/core/math/so3.hpp"

namespace legslam {

KinematicOdometry::KinematicOdometry(const KinematicOdometryConfig& config, size_t feet) : config_(config) {
  if (feet == 0) throw Error("kinematic odometry: at least one foot is needed");
  if (!(config.slip_velocity > 0)) throw Error("kinematic odometry: slip_velocity must be > 0");
  if (!(config.tilt_gain >= 0)) throw Error("kinematic odometry: tilt_gain must be >= 0");
  if (!(config.full_weight_force > 0)) throw Error("kinematic odometry: full_weight_force must be > 0");
  if (!(config.start_gyro_bias_margin >= 0)) throw Error("kinematic odometry: start_gyro_bias_margin must be >= 0");
  memory_.reserve(feet);
  for (size_t i = 0; i < feet; ++i) memory_.push_back({ContactDetector(config.contact)});
}

void KinematicOdometry::setInitialPose(const Pose3& T_odom_base) {
  q_world_base_ = T_odom_base.q.normalized();
  q_prev_ = q_world_base_;
  p_world_base_ = T_odom_base.t;
  attitude_ready_ = true;
  pose_given_ = true;
}

void KinematicOdometry::initializeAttitude(const Eigen::Vector3d& acc_base) {
  // Level from the specific force (it points up when the robot is at rest), yaw 0.
  q_world_base_ = Eigen::Quaterniond::FromTwoVectors(acc_base.normalized(), Eigen::Vector3d::UnitZ());
  const double yaw = yawOf(q_world_base_);
  q_world_base_ = Eigen::Quaterniond(Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ())) * q_world_base_;
  q_prev_ = q_world_base_;
  attitude_ready_ = true;
}

void KinematicOdometry::addImu(const ImuSample& s) {
  ++stats_.imu;
  const Eigen::Matrix3d R_bi = config_.base_imu.R();
  const Eigen::Vector3d acc = R_bi * (s.acc - imu_bias_.acc), gyro_raw = R_bi * (s.gyro - imu_bias_.gyro);
  // Standing still on fixed stance feet the body cannot turn: the gyro then reads its bias.
  if (static_ && config_.gyro_bias_time > 0 && std::isfinite(last_imu_t_) && s.t > last_imu_t_ &&
      (gyro_raw - gyro_bias_).norm() < config_.static_gyro) {
    gyro_bias_ += std::min(1.0, (s.t - last_imu_t_) / config_.gyro_bias_time) * (gyro_raw - gyro_bias_);
  }
  if (config_.start_gyro_bias && static_ && !walked_) {
    if (start_gyro_.empty() || s.t > start_gyro_.back().t_end)
      start_gyro_.push_back({s.t + 0.1, Eigen::Vector3d::Zero(), 0});
    start_gyro_.back().sum += gyro_raw;
    ++start_gyro_.back().n;
  }
  const Eigen::Vector3d gyro = gyro_raw - gyro_bias_;
  if (!attitude_ready_) initializeAttitude(acc);
  // The specific force at the base origin: the IMU's lever arm r adds alpha x r + w x (w x r). Left in, the
  // gait's pitch and roll oscillation reads as a tilt oscillation that rectifies into a steady tilt (simulated
  // factory loop with ideal sensors, IMU 5 cm above the base: the FK lane sank 0.04 m per 100 m; 0.002 with).
  Eigen::Vector3d acc_origin = acc;
  if (std::isfinite(last_imu_t_) && s.t > last_imu_t_) {
    const double dt = s.t - last_imu_t_;
    Eigen::Vector3d w = omega_base_;
    // Tilt correction: turn the estimated "up" (base frame) toward the measured specific force direction.
    const double g = config_.gravity.norm();
    // The body's own acceleration (from the leg odometry's velocity) is removed first, so that walking
    // accelerations do not tilt the estimate.
    const Eigen::Vector3d up_meas = acc_base_ - q_world_base_.conjugate() * a_kin_world_;
    if (config_.tilt_gain > 0 && have_acc_ && std::abs(up_meas.norm() / g - 1.0) < config_.tilt_accept) {
      const Eigen::Vector3d up_est = q_world_base_.conjugate() * Eigen::Vector3d::UnitZ();
      w += config_.tilt_gain * up_meas.normalized().cross(up_est);
    }
    // IMU-propagated body velocity: the reference that slip detection compares stance feet with.
    if (have_acc_) v_ref_ += (q_world_base_ * acc_base_ + config_.gravity) * dt;
    q_world_base_ = (q_world_base_ * so3::expQ(w * dt)).normalized();
    variance_.tail<3>().array() += config_.sigma_rot_per_sqrt_s * config_.sigma_rot_per_sqrt_s * dt;
    const Eigen::Vector3d& r = config_.base_imu.t;
    const Eigen::Vector3d alpha = (gyro - omega_base_) / dt;
    acc_origin -= alpha.cross(r) + gyro.cross(gyro.cross(r));
  }
  last_imu_t_ = s.t;
  omega_base_ = gyro;
  acc_base_ = acc_origin;
  have_acc_ = true;
}

KinematicStep KinematicOdometry::addFeet(double t, const std::vector<FootKinematics>& feet,
                                         const std::vector<FootContact>& contacts) {
  if (feet.size() != memory_.size() || contacts.size() != memory_.size()) {
    throw Error("kinematic odometry: expected " + std::to_string(memory_.size()) + " feet and contacts, got " +
                std::to_string(feet.size()) + " and " + std::to_string(contacts.size()));
  }
  ++stats_.samples;
  const bool first = !std::isfinite(last_t_);
  const double dt = first ? 0.0 : std::max(0.0, t - last_t_);
  const Eigen::Matrix3d R = q_world_base_.toRotationMatrix(), R_prev = q_prev_.toRotationMatrix();
  // Body velocity predicted by the IMU (pulled slowly toward the legs' velocity, see below).
  const Eigen::Vector3d v_pred = v_ref_;

  KinematicStep step;
  step.feet.resize(feet.size());
  Eigen::Vector3d disp_sum = Eigen::Vector3d::Zero(), vel_sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d slip_disp_sum = Eigen::Vector3d::Zero(), slip_vel_sum = Eigen::Vector3d::Zero();
  double w_sum = 0.0, slip_w_sum = 0.0;
  for (size_t i = 0; i < feet.size(); ++i) {
    FootMemory& m = memory_[i];
    FootStatus& st = step.feet[i];
    const FootContact& c = contacts[i];
    st.force = c.force;
    st.contact = c.flag ? m.detector.updateFlag(t, *c.flag) : m.detector.update(t, c.force);
    if (st.contact != m.was_contact) ++stats_.contact_switches;
    if (st.contact && !m.was_contact) {
      m.touchdown = t;
      m.slip = false;
    }
    if (!st.contact) m.slip = false;
    st.p_world = p_world_base_ + R * feet[i].p_base;  // refined below once the base has moved
    if (st.contact) ++step.stance_feet;
    // A foot whose force already fell below the break threshold is lifting off: the hysteresis keeps it in
    // contact for break_time, but it no longer anchors the base.
    const bool unloading = std::isfinite(c.force) && c.force <= config_.contact.break_force;
    const bool settled = st.contact && m.was_contact && !first && !unloading &&
                         t - m.touchdown >= config_.settle_time - 1e-9;
    if (settled && dt > 0) {
      // Body velocity this foot implies if it is fixed in the world.
      const Eigen::Vector3d v_foot_base =
          feet[i].has_velocity ? feet[i].v_base : Eigen::Vector3d((feet[i].p_base - m.p_base_prev) / dt);
      const Eigen::Vector3d v_implied = -R * (v_foot_base + omega_base_.cross(feet[i].p_base));
      st.velocity_error = v_implied - v_pred;
      const double err = st.velocity_error.norm();
      // Hysteresis on the slip flag too: it rises above slip_velocity and clears below half of it.
      const bool slip_now = m.slip ? err > 0.5 * config_.slip_velocity : err > config_.slip_velocity;
      if (slip_now && !m.slip) ++stats_.slips;
      m.slip = slip_now;
      st.slip = slip_now;
      if (slip_now) ++stats_.slip_samples;
      // Contact quality: force margin above the break threshold, and agreement with the IMU prediction.
      double force_q = 1.0;
      if (std::isfinite(c.force)) {
        force_q = std::clamp((c.force - config_.contact.break_force) / config_.full_weight_force,
                             config_.min_weight, 1.0);
      }
      const double r = err / config_.slip_velocity;
      st.weight = force_q / (1.0 + r * r);
      const Eigen::Vector3d d_i = R_prev * m.p_base_prev - R * feet[i].p_base;
      if (!slip_now) {
        st.anchoring = true;
        ++step.anchoring_feet;
        disp_sum += st.weight * d_i;
        vel_sum += st.weight * v_implied;
        w_sum += st.weight;
      } else {
        slip_disp_sum += st.weight * d_i;
        slip_vel_sum += st.weight * v_implied;
        slip_w_sum += st.weight;
      }
    }
    m.was_contact = st.contact;
    m.p_base_prev = feet[i].p_base;
  }

  // Static: every stance foot anchoring and not moving in the base frame.
  bool still = step.anchoring_feet > 0 && step.anchoring_feet == step.stance_feet;
  for (size_t i = 0; i < feet.size() && still; ++i) {
    if (!step.feet[i].contact) continue;
    const Eigen::Vector3d v = feet[i].has_velocity ? feet[i].v_base : Eigen::Vector3d::Zero();
    if (v.norm() > config_.static_foot_velocity) still = false;
  }
  if (!still) static_since_ = std::numeric_limits<double>::quiet_NaN();
  else if (std::isnan(static_since_)) static_since_ = t;
  static_ = still && t - static_since_ >= config_.static_hold_time;
  if (static_) stood_ = true;
  if (config_.start_gyro_bias && stood_ && !still && !walked_) {
    // The first time the robot moves after standing: the mean gyro of the standstill, but for its end.
    walked_ = true;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    size_t n = 0;
    for (const GyroBin& b : start_gyro_) {
      if (b.t_end > t - config_.start_gyro_bias_margin) break;
      sum += b.sum;
      n += b.n;
    }
    if (n > 0) gyro_bias_ = sum / static_cast<double>(n);
    start_gyro_.clear();
    start_gyro_.shrink_to_fit();
  }
  Eigen::Vector3d disp;
  const Eigen::Vector3d v_before = v_world_;
  if (w_sum > 0) {
    disp = disp_sum / w_sum;
    v_world_ = vel_sum / w_sum;
    last_anchor_t_ = t;
  } else if (slip_w_sum > 0) {
    // Every settled stance foot is flagged: their kinematics, down-weighted in the covariance, still beat
    // dead-reckoning on the accelerometer.
    disp = slip_disp_sum / slip_w_sum;
    v_world_ = slip_vel_sum / slip_w_sum;
    w_sum = config_.min_weight;
  } else {
    // No foot anchors: a short hand-over keeps the legs' last velocity, a longer gap coasts on the IMU.
    if (t - last_anchor_t_ > config_.coast_hold_time) v_world_ = v_pred;
    disp = v_world_ * dt;
    if (!first) {
      step.coasting = true;
      ++stats_.coasting_samples;
    }
  }
  if (dt > 0) {
    // The IMU reference follows the anchoring feet with a time constant, so that accelerometer bias cannot
    // build up, while a foot that starts sliding still stands out against it.
    if (w_sum > 0) v_ref_ += std::min(1.0, dt / config_.velocity_blend_time) * (v_world_ - v_ref_);
    const double a = dt / (dt + config_.accel_filter_time);
    a_kin_world_ += a * ((v_world_ - v_before) / dt - a_kin_world_);
  }
  p_world_base_ += disp;
  // Covariance growth: distance- and time-proportional variance, divided by the contact quality.
  if (!first) {
    const double quality = std::max(w_sum, config_.min_weight);
    const double d_xy = disp.head<2>().norm(), d_z = std::abs(disp.z());
    const double rw = config_.sigma_pos_per_sqrt_s * config_.sigma_pos_per_sqrt_s * dt;
    const double sxy = config_.sigma_xy_per_m * (d_xy + d_z), sz = config_.sigma_z_per_m * (d_xy + d_z);
    double extra = 0.0;
    if (step.coasting) extra = std::pow(config_.coast_sigma_per_s * dt, 2);
    variance_[0] += (sxy * sxy + rw) / quality + extra;
    variance_[1] += (sxy * sxy + rw) / quality + extra;
    variance_[2] += (sz * sz + rw) / quality + extra;
  }
  for (size_t i = 0; i < feet.size(); ++i) {
    step.feet[i].p_world = p_world_base_ + R * feet[i].p_base;
    if (step.feet[i].anchoring) step.ground_heights.push_back(step.feet[i].p_world.z());
  }

  LegOdometry& o = step.odometry;
  o.t = t;
  o.pose = Pose3(q_world_base_, p_world_base_);
  o.linear_velocity = R.transpose() * v_world_;
  o.angular_velocity = omega_base_;
  o.covariance = Eigen::Matrix<double, 6, 6>(variance_.asDiagonal());
  q_prev_ = q_world_base_;
  last_t_ = t;
  return step;
}

}  // namespace legslam
