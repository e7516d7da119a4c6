// Legs of the simulated quadruped: trot foot placement, IK, contacts, efforts and FK leg odometry.
#include "legslam/sim/leg_sim.hpp"

#include <algorithm>
#include <cmath>

#include "legslam/core/error.hpp"

namespace legslam::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kStandingWeight = 0.05;  // gait weight below which the robot stands on four feet

void require(bool ok, const char* field, const char* expected) {
  if (!ok) throw Error(std::string("leg.") + field + ": expected " + expected);
}

double sideSign(int leg) { return (leg == 0 || leg == 2) ? 1.0 : -1.0; }   // left legs +y
double frontSign(int leg) { return (leg == 0 || leg == 1) ? 1.0 : -1.0; }  // front legs +x
double phaseOffset(int leg) { return (leg == 0 || leg == 3) ? 0.0 : 0.5; }  // trot pairs FL+RR, FR+RL

double smooth5(double x) {  // quintic smoothstep: zero velocity and acceleration at both ends
  x = std::clamp(x, 0.0, 1.0);
  return x * x * x * (10 - 15 * x + 6 * x * x);
}

double wrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

Eigen::Vector3d hipPosition(const LegGeometry& g, int leg) {
  return {frontSign(leg) * g.hip_x, sideSign(leg) * g.hip_y, 0.0};
}

Eigen::Matrix2d rot2(double yaw) {
  Eigen::Matrix2d R;
  R << std::cos(yaw), -std::sin(yaw), std::sin(yaw), std::cos(yaw);
  return R;
}

void rollPitchOf(const Eigen::Matrix3d& R, double& roll, double& pitch) {  // R = Rz Ry Rx
  pitch = -std::asin(std::clamp(R(2, 0), -1.0, 1.0));
  roll = std::atan2(R(2, 1), R(2, 2));
}

}  // namespace

const std::array<std::string, kLegCount>& legNames() {
  static const std::array<std::string, kLegCount> names{"FL", "FR", "RL", "RR"};
  return names;
}

std::vector<std::string> jointNames() {
  std::vector<std::string> out;
  for (const std::string& leg : legNames())
    for (const char* j : {"_hip_joint", "_thigh_joint", "_calf_joint"}) out.push_back(leg + j);
  return out;
}

std::vector<std::string> footNames() {
  std::vector<std::string> out;
  for (const std::string& leg : legNames()) out.push_back(leg + "_foot");
  return out;
}

Eigen::Vector3d legForwardKinematics(const LegGeometry& g, int leg, const Eigen::Vector3d& q) {
  const double d = sideSign(leg) * g.hip_to_thigh_y;
  const double l1 = g.thigh_length, l2 = g.calf_length;
  const Eigen::Vector3d v(-l1 * std::sin(q[1]) - l2 * std::sin(q[1] + q[2]), d,
                          -l1 * std::cos(q[1]) - l2 * std::cos(q[1] + q[2]));
  return hipPosition(g, leg) + Eigen::AngleAxisd(q[0], Eigen::Vector3d::UnitX()) * v;
}

Eigen::Vector3d legInverseKinematics(const LegGeometry& g, int leg, const Eigen::Vector3d& p_base,
                                     bool* reachable) {
  bool ok = true;
  const Eigen::Vector3d p = p_base - hipPosition(g, leg);
  const double d = sideSign(leg) * g.hip_to_thigh_y;
  const double l1 = g.thigh_length, l2 = g.calf_length;
  // Abduction: the leg plane is rotated about x so that (d, zz) maps onto (p_y, p_z).
  const double yz2 = p.y() * p.y() + p.z() * p.z() - d * d;
  if (yz2 < 0) ok = false;
  const double zz = -std::sqrt(std::max(yz2, 0.0));
  const double q1 = std::atan2(p.z(), p.y()) - std::atan2(zz, d);
  // Sagittal two-link problem in the rotated leg plane.
  const double x = p.x();
  double c3 = (x * x + zz * zz - l1 * l1 - l2 * l2) / (2 * l1 * l2);
  if (c3 > 1.0 || c3 < -1.0) ok = false;
  c3 = std::clamp(c3, -1.0, 1.0);
  const double q3 = -std::acos(c3);  // knee bent backwards
  const double A = l1 + l2 * c3, B = l2 * std::sin(q3);
  const double q2 = std::atan2(-x, -zz) - std::atan2(B, A);
  if (reachable) *reachable = ok;
  return {wrapAngle(q1), wrapAngle(q2), q3};
}

Eigen::Matrix3d legJacobian(const LegGeometry& g, int leg, const Eigen::Vector3d& q) {
  Eigen::Matrix3d J;
  const double h = 1e-6;
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d qp = q, qm = q;
    qp[i] += h;
    qm[i] -= h;
    J.col(i) = (legForwardKinematics(g, leg, qp) - legForwardKinematics(g, leg, qm)) / (2 * h);
  }
  return J;
}

LegSimulator::LegSimulator(const LegSimConfig& config, const GaitTrajectory& trajectory,
                           std::function<double(double, double)> ground, uint64_t seed)
    : config_(config), traj_(trajectory), ground_(std::move(ground)), rng_(seed) {
  const LegSimConfig& c = config_;
  const double f = traj_.config().gait_frequency_hz;
  require(c.rate_hz >= 10 && c.rate_hz <= 2000, "rate_hz", "in [10, 2000]");
  require(c.mass > 0, "mass", "> 0");
  require(c.swing_height >= 0 && c.swing_height < 0.3, "swing_height", "in [0, 0.3) m");
  require(std::abs(c.scale_error) < 0.5, "scale_error", "|scale_error| < 0.5");
  require(std::abs(c.yaw_rate_bias_deg_s) < 10, "yaw_rate_bias_deg_s", "|bias| < 10 deg/s");
  require(c.step_height_sigma >= 0 && c.step_xy_sigma >= 0 && c.attitude_noise_deg >= 0, "step sigmas", ">= 0");
  require(c.attitude_bias_rad.allFinite() && c.attitude_bias_rad.cwiseAbs().maxCoeff() < 0.1, "attitude_bias_rad",
          "finite and below 0.1 rad per axis");
  require(c.slip_rate_per_min >= 0 && c.slip_rate_per_min <= 600, "slip_rate_per_min", "in [0, 600]");
  require(c.slip_magnitude >= 0 && c.slip_magnitude < 0.5, "slip_magnitude", "in [0, 0.5) m");
  require(c.slip_height >= 0 && c.slip_height <= 0.2, "slip_height", "in [0, 0.2] m");
  require(c.slip_duration_s > 0 && c.slip_duration_s <= 0.5 / f, "slip_duration_s", "in (0, stance duration]");
  const double reach = c.geometry.thigh_length + c.geometry.calf_length;
  require(reach > traj_.config().body_height + 0.02, "geometry", "legs longer than the body height");

  // Per-step odometry errors: a step touches down every half stride (alternating trot pairs).
  // Footholds per leg, recursively: a swing whose mid-time finds the robot standing is skipped (the foot stays
  // where it is and keeps contact), otherwise the foot steps to the nominal foothold of its next stance.
  const double half = 0.5 / f;
  const long strides = static_cast<long>(std::ceil(traj_.duration() * f)) + 2;
  for (int leg = 0; leg < kLegCount; ++leg) {
    auto& fh = footholds_[leg];
    auto& stepped = stepped_[leg];
    fh.push_back(nominalFoothold(leg, -1));
    for (long k = -1; k <= strides; ++k) {
      const double t_mid = (k + phaseOffset(leg) + 0.75) / f;
      const bool step = traj_.state(t_mid).gait_weight >= kStandingWeight;
      stepped.push_back(step);
      fh.push_back(step ? nominalFoothold(leg, k + 1) : fh.back());
    }
  }
  // Per-step odometry errors: a step touches down every half stride (alternating trot pairs).
  for (long j = 1; j * half <= traj_.duration(); ++j) {
    const double tj = j * half;
    if (traj_.state(tj - 0.5 * half).gait_weight < kStandingWeight) continue;
    step_times_.push_back(tj);
    const double ex = c.step_xy_sigma * normal_(rng_), ey = c.step_xy_sigma * normal_(rng_);
    step_errors_.push_back({ex, ey, c.step_height_sigma * normal_(rng_)});
    step_error_sums_.push_back(step_error_sums_.empty()
                                   ? Eigen::Vector3d(Eigen::Vector3d::Zero())
                                   : Eigen::Vector3d(step_error_sums_.back() + step_errors_[step_errors_.size() - 2]));
  }
  // Slips: Poisson events while trotting, each on a stance foot from the start of its stance.
  if (c.slip_rate_per_min > 0 && c.slip_magnitude > 0) {
    std::exponential_distribution<double> gap(c.slip_rate_per_min / 60.0);
    std::uniform_int_distribution<int> pick(0, 1);
    double t = gap(rng_);
    while (t < traj_.duration()) {
      const long j = static_cast<long>(std::ceil(t / half));  // next touchdown
      const double t0 = j * half;
      const BodyState s = traj_.state(t0);
      if (t0 + c.slip_duration_s < traj_.duration() && s.gait_weight > 0.5) {
        // Pair touching down at j: even j -> FL/RR (offset 0), odd j -> FR/RL.
        const int leg = (j % 2 == 0) ? (pick(rng_) ? 0 : 3) : (pick(rng_) ? 1 : 2);
        const double yaw = yawOf(s.pose.q);
        // The height is drawn only when asked for, so that bags without it keep their bytes.
        const double height = c.slip_height > 0 ? c.slip_height * std::uniform_real_distribution<double>(0.5, 1.5)(rng_) : 0.0;
        slips_.push_back({t0, leg, -Eigen::Vector2d(std::cos(yaw), std::sin(yaw)), height});
      }
      t = std::max(t0 + half, t + gap(rng_));
    }
  }
}

Eigen::Vector3d LegSimulator::nominalFootBase(int leg) const {
  const LegGeometry& g = config_.geometry;
  return {frontSign(leg) * g.hip_x, sideSign(leg) * (g.hip_y + g.hip_to_thigh_y + config_.stance_width_extra),
          -traj_.config().body_height};
}

Eigen::Vector3d LegSimulator::foothold(int leg, long k) const {
  const auto& fh = footholds_[leg];
  return fh[static_cast<size_t>(std::clamp<long>(k + 1, 0, static_cast<long>(fh.size()) - 1))];
}

bool LegSimulator::steps(int leg, long k) const {
  const auto& st = stepped_[leg];
  return st[static_cast<size_t>(std::clamp<long>(k + 1, 0, static_cast<long>(st.size()) - 1))];
}

Eigen::Vector3d LegSimulator::nominalFoothold(int leg, long k) const {
  // Placed under the nominal foot position of the body at mid-stance, on the terrain.
  const double f = traj_.config().gait_frequency_hz;
  const double tm = std::clamp((k + phaseOffset(leg) + 0.25) / f, 0.0, traj_.duration());
  const Pose3 T = traj_.pose(tm);
  const Eigen::Vector2d xy = T.t.head<2>() + rot2(yawOf(T.q)) * nominalFootBase(leg).head<2>();
  return {xy.x(), xy.y(), ground_(xy.x(), xy.y())};
}

Eigen::Vector2d LegSimulator::slipOffset(int leg, double t) const {
  Eigen::Vector2d off = Eigen::Vector2d::Zero();
  const double f = traj_.config().gait_frequency_hz;
  const long k = static_cast<long>(std::floor(f * t - phaseOffset(leg)));
  for (const Slip& s : slips_) {
    if (s.leg != leg) continue;
    const long ks = static_cast<long>(std::floor(f * s.t0 - phaseOffset(leg) + 1e-9));
    if (ks != k || t < s.t0) continue;  // a slip lasts until the foot lifts off
    off += config_.slip_magnitude * smooth5((t - s.t0) / config_.slip_duration_s) * s.direction;
  }
  return off;
}

Eigen::Vector2d LegSimulator::odomSlipEffect(double t) const {
  Eigen::Vector2d total = Eigen::Vector2d::Zero();
  for (const Slip& s : slips_)
    if (t > s.t0)
      total += Eigen::Vector2d(config_.slip_magnitude, s.height) * smooth5((t - s.t0) / config_.slip_duration_s);
  return total;
}

std::array<Eigen::Vector3d, kLegCount> LegSimulator::footPositions(double t) const {
  const double f = traj_.config().gait_frequency_hz;
  const double w = traj_.state(t).gait_weight;
  std::array<Eigen::Vector3d, kLegCount> out;
  for (int leg = 0; leg < kLegCount; ++leg) {
    const double phase = f * t - phaseOffset(leg);
    const long k = static_cast<long>(std::floor(phase));
    const double frac = phase - k;
    Eigen::Vector3d a = foothold(leg, k);
    if (frac < 0.5) {
      a.head<2>() += slipOffset(leg, t);
      out[leg] = a;
      continue;
    }
    a.head<2>() += slipOffset(leg, (k + phaseOffset(leg) + 0.5) / f - 1e-9);  // where the foot lifted off
    if (!steps(leg, k)) {  // standing: the foot stays on the ground
      out[leg] = a;
      continue;
    }
    const Eigen::Vector3d b = foothold(leg, k + 1);
    const double sigma = (frac - 0.5) / 0.5;
    const double blend = smooth5(sigma);
    out[leg] = a + blend * (b - a);
    // Foot arc 64 s^3 (1 - s)^3: apex swing_height at mid-swing, lift-off and touchdown without a velocity
    // jump (the joint velocities stay continuous).
    const double arc = sigma * (1 - sigma);
    out[leg].z() += config_.swing_height * w * 64.0 * arc * arc * arc;
  }
  return out;
}

bool LegSimulator::inContact(int leg, double t) const {
  const double f = traj_.config().gait_frequency_hz;
  const double phase = f * t - phaseOffset(leg);
  const double k = std::floor(phase);
  if (phase - k < 0.5) return true;
  return !steps(leg, static_cast<long>(k));
}

std::array<double, kLegCount> LegSimulator::normalForces(double t) const {
  const BodyState s = traj_.state(t);
  const double total = config_.mass * std::max(0.0, 9.81 + s.acceleration.z());
  int n = 0;
  for (int leg = 0; leg < kLegCount; ++leg) n += inContact(leg, t) ? 1 : 0;
  std::array<double, kLegCount> out{};
  for (int leg = 0; leg < kLegCount; ++leg) out[leg] = (n > 0 && inContact(leg, t)) ? total / n : 0.0;
  return out;
}

JointState LegSimulator::joints(double t) const {
  const LegGeometry& g = config_.geometry;
  auto angles = [&](double tt) {
    const Pose3 Tinv = traj_.pose(tt).inverse();
    const auto feet = footPositions(tt);
    std::array<Eigen::Vector3d, kLegCount> q;
    for (int leg = 0; leg < kLegCount; ++leg) q[leg] = legInverseKinematics(g, leg, Tinv * feet[leg]);
    return q;
  };
  const double h = 1e-4;  // central differences of the smooth foot motion: error ~h^2 |q'''| < 1e-6 rad/s
  const auto q = angles(t), qp = angles(t + h), qm = angles(t - h);
  const auto forces = normalForces(t);
  const Eigen::Matrix3d R_bw = traj_.pose(t).R().transpose();
  JointState js;
  js.t = t;
  js.names = jointNames();
  for (int leg = 0; leg < kLegCount; ++leg) {
    const Eigen::Vector3d f_base = R_bw * Eigen::Vector3d(0, 0, forces[leg]);
    const Eigen::Vector3d tau = -legJacobian(g, leg, q[leg]).transpose() * f_base;
    for (int j = 0; j < 3; ++j) {
      js.position.push_back(q[leg][j]);
      js.velocity.push_back(wrapAngle(qp[leg][j] - qm[leg][j]) / (2 * h));
      js.effort.push_back(tau[j]);
    }
  }
  return js;
}

JointState LegSimulator::contacts(double t) const {
  const auto forces = normalForces(t);
  JointState js;
  js.t = t;
  js.names = footNames();
  for (int leg = 0; leg < kLegCount; ++leg) {
    js.position.push_back(inContact(leg, t) ? 1.0 : 0.0);
    js.velocity.push_back(0.0);
    js.effort.push_back(forces[leg]);
  }
  return js;
}

Eigen::Vector2d controllerTiltFromImu(const Eigen::Matrix3d& R_world_base, const Eigen::Matrix3d& R_base_imu_true,
                                      const Eigen::Matrix3d& R_base_imu_nominal, const Eigen::Vector3d& acc_bias,
                                      double gravity) {
  // Specific force at rest points up; the filter believes it is up in the base frame through the nominal mount.
  const Eigen::Matrix3d R_world_imu = R_world_base * R_base_imu_true;
  const Eigen::Vector3d f_imu = R_world_imu.transpose() * Eigen::Vector3d(0, 0, gravity) + acc_bias;
  const Eigen::Vector3d up_believed = (R_base_imu_nominal * f_imu).normalized();
  const Eigen::Vector3d up_true = R_world_base.transpose() * Eigen::Vector3d::UnitZ();
  // Believed attitude R E with E = I + [e]x: E^T up_true = up_believed, so e = (up_believed - up_true) x up_true.
  const Eigen::Vector3d e = (up_believed - up_true).cross(up_true);
  const Eigen::Vector3d e_base = e - e.dot(up_true) * up_true;  // no yaw part
  return e_base.head<2>();
}

LegOdometry LegSimulator::odometry(double t) {
  const LegSimConfig& c = config_;
  const BodyState s = traj_.state(t);
  const double half = 0.5 / traj_.config().gait_frequency_hz;
  // Accumulated per-step errors at t, each ramped in linearly over the half stride after its touchdown.
  auto step_error = [&](double tt) {  // steps are >= half apart: at most one is still ramping in
    const size_t n = std::lower_bound(step_times_.begin(), step_times_.end(), tt) - step_times_.begin();
    if (n == 0) return Eigen::Vector3d(Eigen::Vector3d::Zero());
    return Eigen::Vector3d(step_error_sums_[n - 1] +
                           std::min(1.0, (tt - step_times_[n - 1]) / half) * step_errors_[n - 1]);
  };
  const Eigen::Vector2d slip_effect = odomSlipEffect(t);  // slide and chain climb of the slips so far
  const double yaw = yawOf(s.pose.q);
  if (!started_) {
    started_ = true;
    odom_yaw_ = yaw;
    odom_xy_ = s.pose.t.head<2>();
  } else {
    const double dt = t - last_t_;
    const double last_yaw = yawOf(last_true_.q);
    const double dyaw = wrapAngle(yaw - last_yaw);
    const double mid_true = last_yaw + 0.5 * dyaw;
    const double dyaw_odom = dyaw + c.yaw_rate_bias_deg_s * kDeg * dt;
    const double mid_odom = odom_yaw_ + 0.5 * dyaw_odom;
    Eigen::Vector2d d_local = rot2(-mid_true) * (s.pose.t - last_true_.t).head<2>() * (1.0 + c.scale_error);
    // Slips: stance feet assumed fixed, so a foot sliding back reads as extra forward motion.
    const double slip = slip_effect.x();
    d_local.x() += slip - last_slip_;
    last_slip_ = slip;
    const Eigen::Vector3d de = step_error(t) - step_error(last_t_);
    d_local += de.head<2>();
    odom_xy_ += rot2(mid_odom) * d_local;
    odom_yaw_ += dyaw_odom;
    // The chain measures each displacement through the controller's attitude R * E(bias), so its height
    // step gains the z of R (e x d_base) (small angles).
    const Eigen::Vector3d e(c.attitude_bias_rad.x(), c.attitude_bias_rad.y(), 0.0);
    const Eigen::Matrix3d R_mid = last_true_.R();
    tilt_z_ += (R_mid * e.cross(R_mid.transpose() * (s.pose.t - last_true_.t))).z();
  }
  last_t_ = t;
  last_true_ = s.pose;

  double roll, pitch;
  rollPitchOf(s.pose.R(), roll, pitch);
  roll += c.attitude_bias_rad.x() + c.attitude_noise_deg * kDeg * normal_(rng_);
  pitch += c.attitude_bias_rad.y() + c.attitude_noise_deg * kDeg * normal_(rng_);
  const Eigen::Quaterniond q = Eigen::AngleAxisd(odom_yaw_, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  LegOdometry odo;
  odo.t = t;
  const double odom_z = s.pose.t.z() + step_error(t).z() + tilt_z_ + slip_effect.y();
  odo.pose = Pose3(q, Eigen::Vector3d(odom_xy_.x(), odom_xy_.y(), odom_z));
  Eigen::Vector3d v_body = s.pose.R().transpose() * s.velocity;
  v_body.head<2>() *= 1.0 + c.scale_error;
  odo.linear_velocity = v_body;
  odo.angular_velocity = s.omega + Eigen::Vector3d(0, 0, c.yaw_rate_bias_deg_s * kDeg);
  Matrix6d cov = Matrix6d::Zero();
  cov.diagonal() << c.cov_sigma_xy * c.cov_sigma_xy, c.cov_sigma_xy * c.cov_sigma_xy, c.cov_sigma_z * c.cov_sigma_z,
      c.cov_sigma_rot * c.cov_sigma_rot, c.cov_sigma_rot * c.cov_sigma_rot, c.cov_sigma_rot * c.cov_sigma_rot;
  odo.covariance = cov;
  return odo;
}

}  // namespace legslam::sim
