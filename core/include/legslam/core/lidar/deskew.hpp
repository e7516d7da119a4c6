#pragma once
// Motion compensation of a LiDAR sweep.
#include <functional>
#include <vector>

#include "legslam/core/math/pose3.hpp"
#include "legslam/core/measurements.hpp"

namespace legslam {

struct DeskewConfig {
  /// Knot spacing, s: T_ref_at is evaluated every knot_spacing over the scan's time span (and at both ends),
  /// each point is moved with the pose interpolated between its two neighbouring knots.
  double knot_spacing = 0.01;
};

/// Moves every point to the sensor frame at scan.stamp. T_ref_at(dt) is the pose of the sensor at
/// (stamp + dt) expressed in the sensor frame at stamp (rotation and translation). Points keep their time
/// field. Does nothing when the scan has no per-point time.
void deskewScan(Scan& scan, const std::function<Pose3(double dt)>& T_ref_at, const DeskewConfig& config = {});

/// Moves every point to the sensor frame at scan.stamp with the sensor poses `world_at` (T_world_sensor) at
/// stamp + knots[i] (knots ascending from 0), interpolated between neighbouring knots.
void deskewScanAlongKnots(Scan& scan, const std::vector<double>& knots, const std::vector<Pose3>& world_at);

/// Constant body velocity (angular w, linear v, both in the sensor frame at stamp) as a T_ref_at function:
/// T(dt) = Exp([w; v] dt).
inline std::function<Pose3(double)> constantVelocityMotion(const Eigen::Vector3d& w, const Eigen::Vector3d& v) {
  return [w, v](double dt) {
    Vector6d xi;
    xi << w * dt, v * dt;
    return Pose3::exp(xi);
  };
}

}  // namespace legslam
