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
#include <string>
#include <vector>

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

}  // namespace legslam::io
