// Legs: IK against the URDF's own kinematic chain (parsed here, an independent FK), trot contacts and
// forces, stance feet fixed on the terrain, joint velocities and efforts, and the leg-odometry error
// statistics (scale, yaw-rate bias, per-step contact-chain height error) and slips.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <sstream>

#include "legslam/core/error.hpp"
#include "legslam/sim/leg_sim.hpp"
#include "legslam/sim/simulator.hpp"

namespace legslam::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string readFile(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Minimal URDF kinematics: joints with origin xyz/rpy and axis; FK of a link from joint positions.
class UrdfChain {
 public:
  explicit UrdfChain(const std::string& xml) {
    const std::regex joint_re("<joint name=\"([^\"]+)\" type=\"([^\"]+)\">([\\s\\S]*?)</joint>");
    const std::regex parent_re("<parent link=\"([^\"]+)\"");
    const std::regex child_re("<child link=\"([^\"]+)\"");
    const std::regex origin_re("<origin xyz=\"([^\"]+)\" rpy=\"([^\"]+)\"");
    const std::regex axis_re("<axis xyz=\"([^\"]+)\"");
    for (auto it = std::sregex_iterator(xml.begin(), xml.end(), joint_re); it != std::sregex_iterator(); ++it) {
      Joint j;
      j.name = (*it)[1];
      j.revolute = (*it)[2] == "revolute";
      const std::string body = (*it)[3];
      std::smatch m;
      if (std::regex_search(body, m, parent_re)) j.parent = m[1];
      if (std::regex_search(body, m, child_re)) j.child = m[1];
      if (std::regex_search(body, m, origin_re)) {
        j.xyz = vec(m[1]);
        j.rpy = vec(m[2]);
      }
      if (std::regex_search(body, m, axis_re)) j.axis = vec(m[1]);
      by_child_[j.child] = j;
    }
  }
  size_t jointCount() const { return by_child_.size(); }
  /// T_base_link for the given joint positions (by joint name).
  Eigen::Isometry3d fk(const std::string& link, const std::map<std::string, double>& q) const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    std::string l = link;
    while (by_child_.count(l)) {
      const Joint& j = by_child_.at(l);
      Eigen::Isometry3d Tj = Eigen::Isometry3d::Identity();
      Tj.translation() = j.xyz;
      Tj.linear() = (Eigen::AngleAxisd(j.rpy.z(), Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(j.rpy.y(), Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(j.rpy.x(), Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
      if (j.revolute) Tj.linear() = Tj.linear() * Eigen::AngleAxisd(q.at(j.name), j.axis.normalized()).toRotationMatrix();
      T = Tj * T;
      l = j.parent;
    }
    EXPECT_EQ(l, "base_link");
    return T;
  }

 private:
  struct Joint {
    std::string name, parent, child;
    bool revolute = false;
    Eigen::Vector3d xyz{0, 0, 0}, rpy{0, 0, 0}, axis{1, 0, 0};
  };
  static Eigen::Vector3d vec(const std::string& s) {
    std::istringstream is(s);
    Eigen::Vector3d v;
    is >> v.x() >> v.y() >> v.z();
    return v;
  }
  std::map<std::string, Joint> by_child_;
};

std::string urdfPath() { return std::string(LEGSLAM_SOURCE_DIR) + "/config/robots/quadruped.urdf"; }

std::vector<Eigen::Vector2d> ovalLoop(double a = 40, double r = 8) {
  std::vector<Eigen::Vector2d> pts;
  for (double x = 0; x < a; x += 0.5) pts.push_back({x, 0});
  const int n = static_cast<int>(kPi * r / 0.5);
  for (int i = 0; i < n; ++i) {
    const double ang = -0.5 * kPi + kPi * i / n;
    pts.push_back({a + r * std::cos(ang), r + r * std::sin(ang)});
  }
  for (double x = a; x > 0; x -= 0.5) pts.push_back({x, 2 * r});
  for (int i = 0; i < n; ++i) {
    const double ang = 0.5 * kPi + kPi * i / n;
    pts.push_back({r * std::cos(ang), r + r * std::sin(ang)});
  }
  pts.push_back({0, 0});
  return pts;
}

double slope(double x, double y) { return 0.04 * x + 0.2 * std::sin(0.2 * y); }

TEST(LegSim, UrdfFileIsTheSimulatedRobot) {
  const std::string file = readFile(urdfPath());
  ASSERT_FALSE(file.empty()) << urdfPath();
  EXPECT_EQ(file, quadrupedUrdf(LegGeometry{}, LegSimConfig{}.mass));
  const UrdfChain chain(file);
  EXPECT_EQ(chain.jointCount(), 16u);  // 12 revolute + 4 fixed feet
}

TEST(LegSim, InverseKinematicsInvertsTheUrdfChain) {
  const UrdfChain chain(readFile(urdfPath()));
  const LegGeometry g;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> hip(-0.4, 0.4), thigh(-0.6, 1.4), calf(-2.5, -0.4);
  const auto names = jointNames();
  for (int i = 0; i < 200; ++i) {
    for (int leg = 0; leg < kLegCount; ++leg) {
      const Eigen::Vector3d q(hip(rng), thigh(rng), calf(rng));
      // IK returns the branch with the foot below the hip in the leg plane (a standing leg): skip others.
      if (-g.thigh_length * std::cos(q[1]) - g.calf_length * std::cos(q[1] + q[2]) > -0.1) continue;
      std::map<std::string, double> qm;
      for (int j = 0; j < 12; ++j) qm[names[j]] = 0.0;
      for (int j = 0; j < 3; ++j) qm[names[3 * leg + j]] = q[j];
      const Eigen::Vector3d p_urdf = chain.fk(legNames()[leg] + "_foot", qm).translation();
      EXPECT_LT((legForwardKinematics(g, leg, q) - p_urdf).norm(), 1e-12);
      bool reachable = false;
      const Eigen::Vector3d q_ik = legInverseKinematics(g, leg, p_urdf, &reachable);
      EXPECT_TRUE(reachable);
      EXPECT_LT((q_ik - q).norm(), 1e-9) << "leg " << leg;
    }
  }
  bool reachable = true;
  legInverseKinematics(g, 0, Eigen::Vector3d(0.19, 0.13, -0.8), &reachable);
  EXPECT_FALSE(reachable);
}

TEST(LegSim, JointStatesReproduceTheFeetAndTrotContacts) {
  const GaitTrajectory traj(ovalLoop(), slope);
  const LegSimConfig cfg;
  const LegSimulator legs(cfg, traj, slope, 1);
  const UrdfChain chain(readFile(urdfPath()));
  int trot_samples = 0, stand_samples = 0;
  for (double t = 0.0; t < 60.0; t += 0.0371) {
    const JointState js = legs.joints(t);
    ASSERT_EQ(js.names, jointNames());
    ASSERT_EQ(js.position.size(), 12u);
    std::map<std::string, double> q;
    for (int j = 0; j < 12; ++j) q[js.names[j]] = js.position[j];
    const Pose3 T = traj.pose(t);
    const auto feet = legs.footPositions(t);
    const JointState contacts = legs.contacts(t);
    ASSERT_EQ(contacts.names, footNames());
    int in_contact = 0;
    double force = 0;
    for (int leg = 0; leg < kLegCount; ++leg) {
      const Eigen::Vector3d p_world = T * Eigen::Vector3d(chain.fk(legNames()[leg] + "_foot", q).translation());
      EXPECT_LT((p_world - feet[leg]).norm(), 1e-9) << "t=" << t << " leg " << leg;
      const double ground = slope(feet[leg].x(), feet[leg].y());
      const bool contact = contacts.position[leg] > 0.5;
      in_contact += contact;
      force += contacts.effort[leg];
      if (contact) {
        // Stance feet stand on the terrain and stay put (standing still, the robot shuffles by micrometres).
        EXPECT_NEAR(feet[leg].z(), ground, 1e-6);
        const auto later = legs.footPositions(t + 0.004);
        if (legs.inContact(leg, t + 0.004)) {
          EXPECT_LT((later[leg] - feet[leg]).norm(), 1e-6);
        }
      } else {
        EXPECT_GE(feet[leg].z(), ground - 0.01);
        EXPECT_EQ(contacts.effort[leg], 0.0);
      }
      // Efforts: tau = -J^T f with J from the URDF chain (numeric) and f the ground force in the base frame.
      Eigen::Matrix3d J;
      for (int j = 0; j < 3; ++j) {
        auto qp = q, qm = q;
        qp[js.names[3 * leg + j]] += 1e-6;
        qm[js.names[3 * leg + j]] -= 1e-6;
        J.col(j) = (chain.fk(legNames()[leg] + "_foot", qp).translation() -
                    chain.fk(legNames()[leg] + "_foot", qm).translation()) / 2e-6;
      }
      const Eigen::Vector3d f = T.R().transpose() * Eigen::Vector3d(0, 0, contacts.effort[leg]);
      const Eigen::Vector3d tau = -J.transpose() * f;
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(js.effort[3 * leg + j], tau[j], 1e-5);
    }
    const BodyState s = traj.state(t);
    EXPECT_NEAR(force, cfg.mass * (9.81 + s.acceleration.z()), 1e-6);
    if (s.gait_weight > 0.5) {
      EXPECT_EQ(in_contact, 2) << "t=" << t;  // trot: one diagonal pair on the ground
      const bool pair_a = contacts.position[0] > 0.5;
      EXPECT_EQ(contacts.position[3] > 0.5, pair_a);  // FL with RR
      EXPECT_EQ(contacts.position[1] > 0.5, !pair_a);  // FR with RL
      ++trot_samples;
    } else if (s.gait_weight < 0.01) {
      EXPECT_EQ(in_contact, 4);
      ++stand_samples;
    }
    // Joint velocities: derivative of the published positions.
    const JointState a = legs.joints(t - 1e-3), b = legs.joints(t + 1e-3);
    for (int j = 0; j < 12; ++j)
      EXPECT_NEAR(js.velocity[j], (b.position[j] - a.position[j]) / 2e-3, 0.02 + 0.01 * std::abs(js.velocity[j]))
          << "t=" << t << " joint " << js.names[j];
  }
  EXPECT_GT(trot_samples, 500);
  EXPECT_GT(stand_samples, 20);
}

TEST(LegSim, OdometryErrorsMatchTheConfiguration) {
  const GaitTrajectory traj(ovalLoop(120, 15), slope);
  LegSimConfig cfg;
  LegSimulator legs(cfg, traj, slope, 11);
  const double dt = 1.0 / cfg.rate_hz;
  const int n = static_cast<int>(traj.duration() / dt);
  std::vector<LegOdometry> odo(n + 1);
  for (int k = 0; k <= n; ++k) odo[k] = legs.odometry(k * dt);
  // The odom frame coincides with the world at t = 0.
  EXPECT_LT((odo[0].pose.t - traj.pose(0).t).norm(), 1e-12);
  double d_odom = 0, d_true = 0;
  std::vector<double> ts, yaw_err;
  double yaw_acc = 0, last_true = yawOf(traj.pose(0).q), last_odom = yawOf(odo[0].pose.q);
  for (int k = 1; k <= n; ++k) {
    d_odom += (odo[k].pose.t - odo[k - 1].pose.t).head<2>().norm();
    d_true += (traj.pose(k * dt).t - traj.pose((k - 1) * dt).t).head<2>().norm();
    const double yt = yawOf(traj.pose(k * dt).q), yo = yawOf(odo[k].pose.q);
    yaw_acc += std::remainder(yo - last_odom, 2 * kPi) - std::remainder(yt - last_true, 2 * kPi);
    last_true = yt, last_odom = yo;
    ts.push_back(k * dt);
    yaw_err.push_back(yaw_acc);
    ASSERT_TRUE(odo[k].covariance.has_value());
  }
  EXPECT_GT(d_true, 300.0);
  EXPECT_NEAR(d_odom / d_true - 1.0, cfg.scale_error, 0.002);
  // Yaw error grows at the configured rate: least-squares slope.
  double st = 0, se = 0, stt = 0, ste = 0;
  for (size_t i = 0; i < ts.size(); ++i) st += ts[i], se += yaw_err[i], stt += ts[i] * ts[i], ste += ts[i] * yaw_err[i];
  const double m = static_cast<double>(ts.size());
  const double rate = (m * ste - st * se) / (m * stt - st * st);
  EXPECT_NEAR(rate * 180 / kPi, cfg.yaw_rate_bias_deg_s, 0.002);
  // Contact chain: z error changes by one N(0, sigma) per step, no drift on average.
  const double half = 0.5 / traj.config().gait_frequency_hz;
  std::vector<double> inc;
  double prev_err = 0.0;
  for (double ts_step : legs.stepTimes()) {
    const int k = static_cast<int>(std::lround((ts_step + half) / dt));
    if (k > n) break;
    const double err = odo[k].pose.t.z() - traj.pose(k * dt).t.z();
    inc.push_back(err - prev_err);
    prev_err = err;
  }
  ASSERT_GT(inc.size(), 1000u);
  double mean = 0, var = 0;
  for (double v : inc) mean += v;
  mean /= inc.size();
  for (double v : inc) var += (v - mean) * (v - mean);
  const double sigma = std::sqrt(var / (inc.size() - 1));
  EXPECT_NEAR(sigma, cfg.step_height_sigma, 0.1 * cfg.step_height_sigma) << inc.size() << " steps";
  EXPECT_NEAR(mean, 0.0, 4 * cfg.step_height_sigma / std::sqrt(static_cast<double>(inc.size())));
}

TEST(LegSim, SlipsMakeTheOdometryOverReport) {
  const GaitTrajectory traj(ovalLoop(), slope, MotionConfig{}, 90.0);
  LegSimConfig cfg;
  cfg.scale_error = cfg.yaw_rate_bias_deg_s = cfg.step_height_sigma = cfg.step_xy_sigma = 0.0;
  cfg.slip_rate_per_min = 20.0;
  LegSimulator legs(cfg, traj, slope, 3);
  EXPECT_GT(legs.slipCount(), 10u);
  EXPECT_LT(legs.slipCount(), 60u);
  const double dt = 1.0 / cfg.rate_hz;
  LegOdometry prev = legs.odometry(0.0);
  double d_odom = 0, d_true = 0;
  for (double t = dt; t <= traj.duration(); t += dt) {
    const LegOdometry o = legs.odometry(t);
    d_odom += (o.pose.t - prev.pose.t).head<2>().norm();
    d_true += (traj.pose(t).t - traj.pose(t - dt).t).head<2>().norm();
    prev = o;
  }
  EXPECT_NEAR(d_odom - d_true, legs.slipCount() * cfg.slip_magnitude, 0.05 * legs.slipCount() * cfg.slip_magnitude);
}

// The tilt an accelerometer-levelled controller settles to: the IMU's mounting error is taken for the base's
// own tilt, and a horizontal accelerometer bias b reads as a tilt of b / g.
TEST(LegSim, ControllerTiltFromImuTakesMountErrorAndBiasForTilt) {
  const double g = 9.81, a = 0.001;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d pitched = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d rolled = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_LT((controllerTiltFromImu(I, pitched, I, Eigen::Vector3d::Zero(), g) - Eigen::Vector2d(0, a)).norm(), 1e-9);
  EXPECT_LT((controllerTiltFromImu(I, rolled, I, Eigen::Vector3d::Zero(), g) - Eigen::Vector2d(a, 0)).norm(), 1e-9);
  // A known (nominal) mount is no error, on a slope too.
  const Eigen::Matrix3d slope_start = Eigen::AngleAxisd(0.05, Eigen::Vector3d(1, 2, 0).normalized()).toRotationMatrix();
  EXPECT_LT(controllerTiltFromImu(slope_start, pitched, pitched, Eigen::Vector3d::Zero(), g).norm(), 1e-12);
  // Accelerometer bias along x reads as nose-up (negative pitch), along y as positive roll.
  const Eigen::Vector3d bias_x(0.02, 0, 0), bias_y(0, 0.02, 0);
  EXPECT_LT((controllerTiltFromImu(I, I, I, bias_x, g) - Eigen::Vector2d(0, -0.02 / g)).norm(), 1e-7);
  EXPECT_LT((controllerTiltFromImu(I, I, I, bias_y, g) - Eigen::Vector2d(0.02 / g, 0)).norm(), 1e-7);
}

// With a pitch error of the controller's attitude, the contact chain climbs (nose down: descends) by the error
// times the distance walked forward, and the reported pitch carries it.
TEST(LegSim, AttitudeBiasMakesTheContactChainClimb) {
  const auto flat = [](double, double) { return 0.0; };
  const GaitTrajectory traj(ovalLoop(), flat, MotionConfig{}, 0.0);
  LegSimConfig cfg;
  cfg.scale_error = cfg.yaw_rate_bias_deg_s = cfg.step_height_sigma = cfg.step_xy_sigma = 0.0;
  cfg.attitude_noise_deg = 0.0;
  cfg.attitude_bias_rad = Eigen::Vector2d(0.0, 0.002);
  LegSimulator legs(cfg, traj, flat, 5);
  const double dt = 1.0 / cfg.rate_hz;
  double forward = 0.0, pitch_error = 0.0;
  LegOdometry o = legs.odometry(0.0);
  int n = 0;
  for (double t = dt; t <= traj.duration(); t += dt, ++n) {
    o = legs.odometry(t);
    const Pose3 a = traj.pose(t - dt), b = traj.pose(t);
    forward += (a.R().transpose() * (b.t - a.t)).x();
    const auto pitchOf = [](const Eigen::Matrix3d& R) { return std::asin(-R(2, 0)); };  // R = Rz Ry Rx
    pitch_error += pitchOf(o.pose.R()) - pitchOf(b.R());
  }
  ASSERT_GT(forward, 90.0);
  const double dz = o.pose.t.z() - traj.pose(traj.duration()).t.z();
  EXPECT_NEAR(dz, -0.002 * forward, 0.02 * 0.002 * forward) << "forward " << forward << " m";
  EXPECT_NEAR(pitch_error / n, 0.002, 1e-4);
}

TEST(LegSim, BadConfigNamesTheField) {
  const GaitTrajectory traj(ovalLoop(), slope);
  LegSimConfig cfg;
  cfg.slip_rate_per_min = -1;
  try {
    LegSimulator legs(cfg, traj, slope, 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("slip_rate_per_min"), std::string::npos);
  }
}

}  // namespace
}  // namespace legslam::sim
