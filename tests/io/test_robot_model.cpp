// io::RobotModel: URDF (urdfdom) -> KDL chains -> foot position and velocity in the base frame.
// Oracles: closed-form FK of a tiny hand-written leg, the simulator's independent analytic leg FK on
// config/robots/quadruped.urdf, and numeric differentiation for the velocities.
#include <gtest/gtest.h>

#include <cmath>

#include "legslam/core/error.hpp"
#include "legslam/io/config_loader.hpp"
#include "legslam/io/robot_model.hpp"
#include "legslam/sim/leg_sim.hpp"

namespace legslam::io {
namespace {

// Leg A: hip (x axis) at (0.2, 0.1, 0), knee (y axis) 0.3 below, foot 0.25 below the knee.
// Leg B: one joint whose origin is yawed by +90 deg, so that its local x axis is the base y axis; foot 0.4
// below. A fixed sensor link hangs off the base.
const char* kTinyUrdf = R"(<?xml version="1.0"?>
<robot name="tiny">
  <link name="base"/>
  <link name="thigh"/><link name="calf"/><link name="foot_a"/>
  <link name="shank_b"/><link name="foot_b"/><link name="imu"/>
  <joint name="hip" type="revolute"><parent link="base"/><child link="thigh"/>
    <origin xyz="0.2 0.1 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="knee" type="revolute"><parent link="thigh"/><child link="calf"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="foot_a_fixed" type="fixed"><parent link="calf"/><child link="foot_a"/><origin xyz="0 0 -0.25"/></joint>
  <joint name="yawed" type="continuous"><parent link="base"/><child link="shank_b"/>
    <origin xyz="-0.2 0 0" rpy="0 0 1.5707963267948966"/><axis xyz="1 0 0"/></joint>
  <joint name="foot_b_fixed" type="fixed"><parent link="shank_b"/><child link="foot_b"/><origin xyz="0 0 -0.4"/></joint>
  <joint name="imu_fixed" type="fixed"><parent link="base"/><child link="imu"/><origin xyz="0.05 0 0.1" rpy="0 0 0.5"/></joint>
</robot>)";

/// Hand-computed: p_A = (0.2, 0.1, 0) + Rx(q1) [(0, 0, -0.3) + Ry(q2) (0, 0, -0.25)].
Eigen::Vector3d footA(double q1, double q2) {
  const Eigen::Vector3d v(-0.25 * std::sin(q2), 0.0, -0.3 - 0.25 * std::cos(q2));
  return {0.2 + v.x(), 0.1 + v.y() * std::cos(q1) - v.z() * std::sin(q1), v.y() * std::sin(q1) + v.z() * std::cos(q1)};
}
/// Hand-computed: p_B = (-0.2, 0, 0) + Rz(90 deg) Rx(q3) (0, 0, -0.4) = (-0.2 - 0.4 sin q3, 0, -0.4 cos q3).
Eigen::Vector3d footB(double q3) { return {-0.2 - 0.4 * std::sin(q3), 0.0, -0.4 * std::cos(q3)}; }

JointState state(double q1, double q2, double q3, std::vector<double> vel = {}) {
  JointState js;
  js.names = {"yawed", "knee", "hip"};  // any order: matched by name
  js.position = {q3, q2, q1};
  js.velocity = std::move(vel);
  return js;
}

TEST(RobotModel, ForwardKinematicsMatchesHandComputedLeg) {
  const RobotModel m = RobotModel::fromXml(kTinyUrdf, "tiny.urdf", "base", {"foot_a", "foot_b"});
  ASSERT_EQ(m.legJoints().size(), 2u);
  EXPECT_EQ(m.legJoints()[0], (std::vector<std::string>{"hip", "knee"}));
  EXPECT_EQ(m.legJoints()[1], (std::vector<std::string>{"yawed"}));
  for (const auto& q : std::vector<Eigen::Vector3d>{{0, 0, 0}, {0.3, 0.5, -0.7}, {-1.1, 2.0, 0.4}, {2.5, -0.9, 3.0}}) {
    const auto feet = m.feet(state(q[0], q[1], q[2]));
    ASSERT_EQ(feet.size(), 2u);
    EXPECT_LT((feet[0].p_base - footA(q[0], q[1])).norm(), 1e-12) << q.transpose();
    EXPECT_LT((feet[1].p_base - footB(q[2])).norm(), 1e-12) << q.transpose();
    EXPECT_FALSE(feet[0].has_velocity);
  }
  // A numeric spot value of the hand computation (q1 = 0.3, q2 = 0.5).
  EXPECT_LT((footA(0.3, 0.5) - Eigen::Vector3d(0.080144, 0.253493, -0.496198)).norm(), 2e-6);  // 6 digits
  // Fixed links: T_base_imu from the URDF origin.
  const Pose3 imu = m.linkPose("imu");
  EXPECT_LT((imu.t - Eigen::Vector3d(0.05, 0, 0.1)).norm(), 1e-12);
  EXPECT_NEAR(yawOf(imu.q), 0.5, 1e-12);
}

TEST(RobotModel, FootVelocityIsTheTimeDerivativeOfPosition) {
  const RobotModel m = RobotModel::fromXml(kTinyUrdf, "tiny.urdf", "base", {"foot_a", "foot_b"});
  const Eigen::Vector3d q(0.4, -0.8, 1.2), qd(0.7, -1.3, 2.1);
  const auto feet = m.feet(state(q[0], q[1], q[2], {qd[2], qd[1], qd[0]}));
  const double h = 1e-6;
  const Eigen::Vector3d qp = q + h * qd, qm = q - h * qd;
  const Eigen::Vector3d va = (footA(qp[0], qp[1]) - footA(qm[0], qm[1])) / (2 * h);
  const Eigen::Vector3d vb = (footB(qp[2]) - footB(qm[2])) / (2 * h);
  ASSERT_TRUE(feet[0].has_velocity);
  EXPECT_LT((feet[0].v_base - va).norm(), 1e-7);
  EXPECT_LT((feet[1].v_base - vb).norm(), 1e-7);
}

TEST(RobotModel, UnnamedJointStatesUseTheConfiguredOrder) {
  const RobotModel m = RobotModel::fromXml(kTinyUrdf, "tiny.urdf", "base", {"foot_a"}, {"knee", "hip", "yawed"});
  JointState js;
  js.position = {0.5, 0.3, 0.0};
  EXPECT_LT((m.feet(js)[0].p_base - footA(0.3, 0.5)).norm(), 1e-12);
}

std::string messageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no legslam::Error thrown)";
}

TEST(RobotModel, ErrorsNameTheMissingLinkOrJoint) {
  using V = std::vector<std::string>;
  std::string msg = messageOf([] { RobotModel::fromXml(kTinyUrdf, "tiny.urdf", "base", {"foot_a", "FL_foot"}); });
  EXPECT_NE(msg.find("tiny.urdf"), std::string::npos) << msg;
  EXPECT_NE(msg.find("foot link 'FL_foot'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("foot_b"), std::string::npos) << msg;  // lists the links it has
  msg = messageOf([] { RobotModel::fromXml(kTinyUrdf, "tiny.urdf", "trunk", {"foot_a"}); });
  EXPECT_NE(msg.find("base link 'trunk'"), std::string::npos) << msg;
  msg = messageOf([] { RobotModel::fromXml(kTinyUrdf, "tiny.urdf", "base", {"foot_a"}, V{"hip", "ankle"}); });
  EXPECT_NE(msg.find("joint 'ankle'"), std::string::npos) << msg;
  msg = messageOf([] { RobotModel::fromXml("<robot name='x'><link", "broken.urdf", "base", {"foot_a"}); });
  EXPECT_NE(msg.find("broken.urdf: not a valid URDF"), std::string::npos) << msg;
  msg = messageOf([] { RobotModel::load("/nonexistent/robot.urdf", "base", {"foot_a"}); });
  EXPECT_NE(msg.find("/nonexistent/robot.urdf: cannot open"), std::string::npos) << msg;
  msg = messageOf([] { RobotModel::fromXml(kTinyUrdf, "tiny.urdf", "base", {}); });
  EXPECT_NE(msg.find("no foot links"), std::string::npos) << msg;
  // A joint state lacking a joint of a leg chain.
  const RobotModel m = RobotModel::fromXml(kTinyUrdf, "tiny.urdf", "base", {"foot_a"});
  JointState js;
  js.names = {"hip"};
  js.position = {0.1};
  msg = messageOf([&] { m.feet(js); });
  EXPECT_NE(msg.find("joint 'knee' of foot 'foot_a' is missing"), std::string::npos) << msg;
  js.names = {"hip", "knee"};
  js.position = {0.1, std::nan("")};
  msg = messageOf([&] { m.feet(js); });
  EXPECT_NE(msg.find("joint 'knee' of foot 'foot_a' is not finite"), std::string::npos) << msg;
  msg = messageOf([&] { m.linkPose("camera"); });
  EXPECT_NE(msg.find("link 'camera'"), std::string::npos) << msg;
}

TEST(RobotModel, SimulatedQuadrupedUrdfAgreesWithTheSimulatorsAnalyticLegs) {
  const RobotModel m = RobotModel::load(std::string(LEGSLAM_SOURCE_DIR) + "/config/robots/quadruped.urdf",
                                        "base_link", sim::footNames());
  const sim::LegGeometry g;
  const std::vector<std::string> names = sim::jointNames();
  for (int trial = 0; trial < 20; ++trial) {
    JointState js;
    js.names = names;
    for (int j = 0; j < 12; ++j) js.position.push_back(std::sin(1.7 * trial + 0.9 * j) * 1.2);
    const auto feet = m.feet(js);
    for (int leg = 0; leg < sim::kLegCount; ++leg) {
      const Eigen::Vector3d q(js.position[3 * leg], js.position[3 * leg + 1], js.position[3 * leg + 2]);
      EXPECT_LT((feet[leg].p_base - sim::legForwardKinematics(g, leg, q)).norm(), 1e-9) << leg << " " << trial;
    }
  }
}


TEST(RobotModel, FootForcesFromJointEffortsMatchTheSimulatorsStatics) {
  // The simulator's efforts are tau = -J^T f with its own analytic leg Jacobian; the model recovers f from
  // the URDF through KDL's Jacobian.
  const RobotModel m = RobotModel::load(std::string(LEGSLAM_SOURCE_DIR) + "/config/robots/quadruped.urdf",
                                        "base_link", sim::footNames());
  const sim::LegGeometry g;
  for (int trial = 0; trial < 10; ++trial) {
    JointState js;
    js.names = sim::jointNames();
    std::vector<Eigen::Vector3d> forces;
    for (int leg = 0; leg < sim::kLegCount; ++leg) {
      // A stance-like posture (knee bent, away from the singular straight leg) and a force of up to 150 N.
      const Eigen::Vector3d q(0.2 * std::sin(trial + leg), 0.7 + 0.2 * std::cos(trial), -1.4 + 0.1 * leg);
      const Eigen::Vector3d f(10.0 * std::sin(trial), -5.0 * leg, 80.0 + 7.0 * trial);
      const Eigen::Vector3d tau = -sim::legJacobian(g, leg, q).transpose() * f;
      for (int j = 0; j < 3; ++j) {
        js.position.push_back(q[j]);
        js.effort.push_back(tau[j]);
      }
      forces.push_back(f);
    }
    const auto est = m.footForces(js);
    for (int leg = 0; leg < sim::kLegCount; ++leg) {
      EXPECT_LT((est[leg] - forces[leg]).norm(), 1e-6) << leg << " " << trial;
    }
  }
  JointState no_effort;
  no_effort.names = sim::jointNames();
  no_effort.position.assign(12, 0.3);
  EXPECT_THROW(m.footForces(no_effort), Error);
}

TEST(RobotModel, ConfigKeysForFkOdometryReadAndRoundTrip) {
  const RunConfig c = parseConfig(
      "robot: {urdf: /r.urdf, foot_links: [a, b], base_link: trunk, joint_names: [j1, j2], contact_flags: true,\n"
      "        contact_make_force: 150, contact_break_force: 120, contact_time: 0.02, slip_velocity: 0.5}\n"
      "kinematic: {source: joints}\n",
      "test.yaml");
  EXPECT_EQ(c.robot.leg_odometry_source, "joints");
  EXPECT_EQ(c.robot.base_link, "trunk");
  EXPECT_EQ(c.robot.joint_names, (std::vector<std::string>{"j1", "j2"}));
  EXPECT_TRUE(c.robot.contact_flags);
  EXPECT_DOUBLE_EQ(c.robot.fk.contact.make_force, 150.0);
  EXPECT_DOUBLE_EQ(c.robot.fk.contact.break_force, 120.0);
  EXPECT_DOUBLE_EQ(c.robot.fk.contact.break_time, 0.02);
  EXPECT_DOUBLE_EQ(c.robot.fk.slip_velocity, 0.5);
  const RunConfig back = parseConfig(dumpConfig(c), "dump.yaml");
  EXPECT_EQ(back.robot.leg_odometry_source, "joints");
  EXPECT_EQ(back.robot.joint_names, c.robot.joint_names);
  EXPECT_DOUBLE_EQ(back.robot.fk.contact.make_force, 150.0);
  std::string msg = messageOf([] { parseConfig("kinematic: {source: legs}\n", "test.yaml"); });
  EXPECT_NE(msg.find("kinematic.source"), std::string::npos) << msg;
  msg = messageOf([] { parseConfig("robot: {contact_make_force: 10, contact_break_force: 20}\n", "test.yaml"); });
  EXPECT_NE(msg.find("robot.contact_break_force"), std::string::npos) << msg;
  EXPECT_EQ(parseConfig("", "empty.yaml").robot.leg_odometry_source, "controller");  // default: unchanged behaviour
}

}  // namespace
}  // namespace legslam::io
