#pragma once
// A sudden height jump of the leg odometry's contact chain, seen against the IMU's vertical motion.
//
// A foot that slips or sinks under load while the odometry takes it for fixed makes the chain jump by a few
// centimetres within a fraction of a second; the body did not. Between two keyframes (about a second) the
// IMU, propagated from the first keyframe's state, follows the body's height to within millimetres apart from
// a slow error (the velocity and bias estimates: a line and a parabola over that second), and the odometry
// carries the same body motion (the trot's bounce) plus its own errors. Their difference is therefore smooth
// except where the chain jumped: fitting it with a parabola plus one step finds the jump, far below what one
// keyframe step compared with the LiDAR's can tell (that comparison has ~1.3 cm of noise per step).
#include <optional>
#include <vector>

namespace legslam {

struct ChainJump {
  double height = 0;  ///< m, the odometry's height minus the IMU's after the step, less before it
  double time = 0;    ///< s, where the step was placed
  /// m, the odometry's height change less the IMU's over the keyframe step (from the older keyframe to the
  /// newer), jump included: what the slip check compares with the LiDAR's disagreement.
  double step_change = 0;
};

/// The best fit of odometry_z - imu_z over `times` (increasing, same length as both) by a parabola (the IMU's
/// velocity and bias errors) plus one step; the step is placed between two samples, after `earliest` and with
/// at least `min_side` seconds of samples on each side. nullopt when fewer than eight samples or no place is
/// left for the step.
std::optional<ChainJump> fitChainJump(const std::vector<double>& times, const std::vector<double>& odometry_z,
                                      const std::vector<double>& imu_z, double earliest, double min_side);

}  // namespace legslam
