#pragma once
// What the kinematic lane needs from a robot model: each foot's position and velocity in the base frame,
// computed from raw joint measurements. The core only sees this interface; io::RobotModel implements it
// from a URDF (KDL), so that the core stays free of URDF and KDL.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "legslam/core/measurements.hpp"

namespace legslam {

/// One foot's kinematics relative to the base, from the joints of its leg.
struct FootKinematics {
  Eigen::Vector3d p_base{Eigen::Vector3d::Zero()};  ///< foot point in the base frame, m
  /// d/dt p_base from the joint velocities, base frame, m/s (zero when has_velocity is false)
  Eigen::Vector3d v_base{Eigen::Vector3d::Zero()};
  bool has_velocity = false;  ///< the joint state carried velocities for every joint of this leg
};

class LegKinematics {
 public:
  virtual ~LegKinematics() = default;
  /// Foot link names, in the order feet() returns them.
  virtual const std::vector<std::string>& footNames() const = 0;
  /// Forward kinematics of every foot. Throws legslam::Error naming a joint the state lacks.
  virtual std::vector<FootKinematics> feet(const JointState& joints) const = 0;
};

}  // namespace legslam
