// Real data: 12 s of the iCub humanoid walking about 1 m (ami-iit/paper_ramadoss_2021_icra_proprioceptive-
// base-estimator, matlab/resources/walking.mat, as CSV: one row per channel, one column per sample).
// The FK of io::RobotModel on the robot's own URDF, the force contact hysteresis and the kinematic odometry
// are checked against the Vicon base trajectory and the foot pose channels.
//
// Joint order of estimatorJointsPos: the source repository's matlab/main.m loads its model with this
// joint list (experiment.joints_list), base link root_link, soles l_sole / r_sole, IMU root_link_imu_acc
// (on the same origin as the root_link_imu_frame link), and contact Schmitt triggers that make at 150 N and
// break at 120 N with 10 ms hold times (matlab/+Config/configSchmittParams.m).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "legslam/core/kinematic/kinematic_odometry.hpp"
#include "legslam/core/math/so3.hpp"
#include "legslam/io/robot_model.hpp"

namespace legslam::io {
namespace {

const std::string kDir = std::string(LEGSLAM_DATA_DIR) + "/icub_walking/";

const std::vector<std::string> kJoints = {
    "neck_pitch",  "neck_roll",     "neck_yaw",      "torso_pitch",     "torso_roll",      "torso_yaw",
    "l_shoulder_pitch", "l_shoulder_roll", "l_shoulder_yaw", "l_elbow", "r_shoulder_pitch", "r_shoulder_roll",
    "r_shoulder_yaw", "r_elbow",    "l_hip_pitch",   "l_hip_roll",      "l_hip_yaw",       "l_knee",
    "l_ankle_pitch", "l_ankle_roll", "r_hip_pitch",  "r_hip_roll",      "r_hip_yaw",       "r_knee",
    "r_ankle_pitch", "r_ankle_roll"};

/// Rows of a CSV (one channel per row).
std::vector<std::vector<double>> readRows(const std::string& name) {
  std::ifstream in(kDir + name);
  if (!in) throw std::runtime_error(kDir + name + ": cannot open");
  std::vector<std::vector<double>> rows;
  std::string line, cell;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    while (std::getline(ss, cell, ',')) row.push_back(std::stod(cell));
    rows.push_back(std::move(row));
  }
  return rows;
}

Eigen::Matrix3d rpyToR(double r, double p, double y) {
  return (Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

struct Data {
  std::vector<double> t, lf_force, rf_force;
  std::vector<std::vector<double>> q, qd, acc, gyro, base_pos, base_rpy, lf_pos, rf_pos;
  size_t n = 0;
  Data() {
    t = readRows("estimatorJointsTime.csv").at(0);
    q = readRows("estimatorJointsPos.csv");
    qd = readRows("estimatorJointsVel.csv");
    acc = readRows("imuAcc.csv");
    gyro = readRows("imuOmega.csv");
    base_pos = readRows("linkBasePos.csv");
    base_rpy = readRows("linkBaseRot.csv");
    lf_pos = readRows("lfPos.csv");
    rf_pos = readRows("rfPos.csv");
    lf_force = readRows("lfForceZ.csv").at(0);
    rf_force = readRows("rfForceZ.csv").at(0);
    n = t.size();
  }
  JointState joints(size_t i) const {
    JointState js;
    js.t = t[i];
    js.names = kJoints;
    for (size_t j = 0; j < kJoints.size(); ++j) {
      js.position.push_back(q[j][i]);
      js.velocity.push_back(qd[j][i]);
    }
    return js;
  }
  Pose3 base(size_t i) const {
    return Pose3(rpyToR(base_rpy[0][i], base_rpy[1][i], base_rpy[2][i]),
                 Eigen::Vector3d(base_pos[0][i], base_pos[1][i], base_pos[2][i]));
  }
  Eigen::Vector3d col(const std::vector<std::vector<double>>& m, size_t i) const { return {m[0][i], m[1][i], m[2][i]}; }
};

const Data& data() {
  static const Data d;  // read once per test binary
  return d;
}

RobotModel icub() { return RobotModel::load(kDir + "model.urdf", "root_link", {"l_sole", "r_sole"}); }

TEST(IcubWalking, DataShape) {
  const Data& d = data();
  ASSERT_EQ(d.q.size(), kJoints.size());
  EXPECT_GT(d.n, 1000u);
  EXPECT_NEAR(d.t.back() - d.t.front(), 12.0, 0.5);
  for (const auto* rows : {&d.q, &d.qd, &d.acc, &d.gyro, &d.base_pos, &d.base_rpy, &d.lf_pos, &d.rf_pos}) {
    for (const auto& r : *rows) ASSERT_EQ(r.size(), d.n);
  }
}

TEST(IcubWalking, FootPositionsFromFkAgreeWithTheFootPoseChannels) {
  const Data& d = data();
  const RobotModel m = icub();
  double max_l = 0, max_r = 0, max_dist = 0;
  for (size_t i = 0; i < d.n; ++i) {
    const auto feet = m.feet(d.joints(i));
    const Pose3 T = d.base(i);
    max_l = std::max(max_l, (T * feet[0].p_base - d.col(d.lf_pos, i)).norm());
    max_r = std::max(max_r, (T * feet[1].p_base - d.col(d.rf_pos, i)).norm());
    // Frame-free check: foot-to-foot distance.
    const double dist_fk = (feet[0].p_base - feet[1].p_base).norm();
    const double dist_ch = (d.col(d.lf_pos, i) - d.col(d.rf_pos, i)).norm();
    max_dist = std::max(max_dist, std::abs(dist_fk - dist_ch));
  }
  std::printf("Vicon base * FK vs foot channels: max |dl| %.4f m, |dr| %.4f m; foot-to-foot distance max diff %.4f m\n",
              max_l, max_r, max_dist);
  // The foot-to-foot distance is independent of the base pose: FK with this joint order reproduces the
  // channels to 0.6 mm (a wrong order or wrong sole frames would be off by centimetres). The world positions
  // agree to about 1 cm only: the channels come from the source's own pipeline, not from Vicon * FK.
  EXPECT_LT(max_dist, 0.002);
  EXPECT_LT(std::max(max_l, max_r), 0.02);
}


struct OdometryRun {
  double max_error = 0, final_error = 0, max_z_error = 0, path = 0, max_rot_error = 0;
  KinematicOdometryStats stats;
  int double_support = 0, single_support = 0;
};

OdometryRun runOdometry(const KinematicOdometryConfig& cfg) {
  const Data& d = data();
  const RobotModel m = icub();
  KinematicOdometry odo(cfg, 2);
  odo.setInitialPose(d.base(0));
  OdometryRun r;
  for (size_t i = 0; i < d.n; ++i) {
    ImuSample imu;
    imu.t = d.t[i];
    imu.acc = d.col(d.acc, i);
    imu.gyro = d.col(d.gyro, i);
    odo.addImu(imu);
    std::vector<FootContact> c(2);
    c[0].force = d.lf_force[i];
    c[1].force = d.rf_force[i];
    const KinematicStep step = odo.addFeet(d.t[i], m.feet(d.joints(i)), c);
    const Pose3 gt = d.base(i);
    const Eigen::Vector3d e = step.odometry.pose.t - gt.t;
    r.max_error = std::max(r.max_error, e.norm());
    r.max_z_error = std::max(r.max_z_error, std::abs(e.z()));
    r.max_rot_error = std::max(r.max_rot_error, so3::log(gt.q.conjugate() * step.odometry.pose.q).norm());
    r.final_error = e.norm();
    if (i > 0) r.path += (gt.t - d.base(i - 1).t).norm();
    r.double_support += step.stance_feet == 2;
    r.single_support += step.stance_feet == 1;
  }
  r.stats = odo.stats();
  return r;
}

KinematicOdometryConfig icubConfig() {
  KinematicOdometryConfig cfg;
  cfg.base_imu = icub().linkPose("root_link_imu_frame");
  // The source's Schmitt trigger (configSchmittParams.m): make 150 N, break 120 N, 10 ms each.
  cfg.contact = {150.0, 120.0, 0.01, 0.01};
  cfg.full_weight_force = 150.0;  // about half the robot's weight above the break threshold
  return cfg;
}

TEST(IcubWalking, FkLegOdometryFollowsTheViconBase) {
  const OdometryRun r = runOdometry(icubConfig());
  std::printf("iCub FK leg odometry over %.2f m of Vicon path: max position error %.4f m, final %.4f m, max |dz| "
              "%.4f m, max rotation error %.2f deg; contact switches %zu, slips %zu, coasting %zu samples, "
              "double/single support %d/%d samples\n",
              r.path, r.max_error, r.final_error, r.max_z_error, r.max_rot_error * 180 / M_PI, r.stats.contact_switches,
              r.stats.slips, r.stats.coasting_samples, r.double_support, r.single_support);
  EXPECT_GT(r.path, 0.8);
  EXPECT_GT(r.stats.contact_switches, 10u);  // the robot stepped
  // Bound: purely proprioceptive odometry (no Vicon, no vision) over a ~1 m walk with six steps, measured
  // 8.8 cm max / 7.6 cm final (7.6 % of the 1.0 m net displacement). 12 cm leaves ~35 % margin and still
  // fails for a wrong IMU rotation (identity or inverted were tried: errors of 1.1 to 1.2 m); the joint order
  // is checked by the foot-distance test above.
  EXPECT_LT(r.max_error, 0.12);
  EXPECT_LT(r.max_z_error, 0.03);  // measured 1.2 cm: the stance anchoring keeps elevation
  EXPECT_LT(r.max_rot_error, 10.0 * M_PI / 180);  // gyro integration with tilt correction: measured 5.9 deg
}

}  // namespace
}  // namespace legslam::io
