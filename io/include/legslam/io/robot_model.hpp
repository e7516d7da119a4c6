#pragma once
// A robot's legs from its URDF: forward kinematics of each foot link relative to the base link, through
// urdfdom (parsing) and orocos KDL (chains, position and velocity solvers). KDL and urdfdom stay inside
// io/src; this header exposes legslam types only.
//
//   auto model = io::RobotModel::load("robot.urdf", "base_link", {"FL_foot", "FR_foot", "RL_foot", "RR_foot"});
//   std::vector<FootKinematics> feet = model.feet(joint_state);   // p_base, v_base per foot
//
// Joint values are matched by name: JointState::names are URDF joint names. A JointState without names is
// read in the order of `joint_names` given at load time (the order of the robot's joint-state arrays).
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "legslam/core/kinematic/kinematic_odometry.hpp"
#include "legslam/core/kinematic/leg_kinematics.hpp"
#include "legslam/core/math/pose3.hpp"

namespace legslam::io {

class RobotModel final : public LegKinematics {
 public:
  /// Loads a URDF file. Throws legslam::Error naming the file and, where it applies, the missing base link,
  /// foot link or joint name (with the names the model does have).
  static RobotModel load(const std::string& urdf_path, const std::string& base_link,
                         const std::vector<std::string>& foot_links,
                         const std::vector<std::string>& joint_names = {});
  /// The same from URDF text; `source` names it in errors.
  static RobotModel fromXml(const std::string& urdf_xml, const std::string& source, const std::string& base_link,
                            const std::vector<std::string>& foot_links,
                            const std::vector<std::string>& joint_names = {});

  const std::vector<std::string>& footNames() const override;
  /// FK of every foot. Throws legslam::Error naming the first joint of a leg chain that the state lacks
  /// (or whose value is not finite).
  std::vector<FootKinematics> feet(const JointState& joints) const override;
  /// Ground reaction force on each foot in the base frame from the joint efforts (tau = -J^T f); NaN for a
  /// foot whose joints lack a finite position or effort. Throws legslam::Error when the state carries no
  /// effort per joint.
  std::vector<Eigen::Vector3d> footForces(const JointState& joints) const;

  /// Moving joints on the base-to-foot chains, per foot in chain order (URDF names).
  const std::vector<std::vector<std::string>>& legJoints() const;
  /// T_base_link at the given joint state for any link of the model (e.g. the IMU link); joints the state
  /// lacks count as 0. Throws legslam::Error for an unknown link.
  Pose3 linkPose(const std::string& link, const JointState& joints = {}) const;
  const std::string& baseLink() const;

 private:
  struct Impl;
  explicit RobotModel(std::shared_ptr<const Impl> impl);
  std::shared_ptr<const Impl> impl_;
};


/// legslam's own leg odometry from a bag's raw topics: joint states through the robot model, foot contacts
/// (sensor_msgs/JointState, one entry per foot link name: position = 0/1 flag, effort = normal force), IMU.
/// Each joint state yields one LegOdometry sample (T_odom_base) for Estimator::addLegOdometry.
class LegOdometryFromJoints {
 public:
  /// use_contact_flags: take the contact message's flag (position) instead of running the force hysteresis
  /// on its effort.
  LegOdometryFromJoints(RobotModel model, const KinematicOdometryConfig& config, bool use_contact_flags);
  void addImu(const ImuSample& sample) { odometry_.addImu(sample); }
  void setImuBias(const ImuBias& bias) { odometry_.setImuBias(bias); }
  /// Contacts from the joint efforts (the normal force is the base-frame z of footForces) instead of a
  /// foot-contact topic.
  void useJointEffort(bool on) { use_effort_ = on; }
  /// Keeps the newest contact state of each foot named in the message (other names are ignored).
  void addFootContacts(const JointState& contacts);
  /// FK + contacts -> one odometry sample; nullopt until every foot has had a contact message. Throws
  /// legslam::Error naming a missing joint.
  std::optional<LegOdometry> addJointState(const JointState& joints);
  const KinematicOdometryStats& stats() const { return odometry_.stats(); }

 private:
  RobotModel model_;
  KinematicOdometry odometry_;
  bool use_flags_;
  bool use_effort_ = false;
  std::vector<std::optional<FootContact>> contacts_;
};

}  // namespace legslam::io
