#pragma once
// Rigid alignments between an estimated and a reference trajectory (header compiles as C++17).
#include <Eigen/Core>
#include <vector>

#include "legslam/core/math/pose3.hpp"

namespace legslam::eval {

/// Least-squares rigid transform (rotation + translation, no scale; Umeyama 1991) such that
/// dst_i ~ T * src_i. Throws legslam::Error when the sizes differ or no points are given. With fewer than
/// 3 non-collinear points the rotation is not unique; the SVD then picks one of the minimizers.
Pose3 umeyamaAlignment(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst);

/// Rotation about world z by yaw (radians).
Eigen::Quaterniond yawRotation(double yaw);

/// Translation + yaw transform T such that T * est_first has gt_first's position and yaw. Roll and
/// pitch are never touched: both world frames are gravity-aligned, and aligning them would hide a tilt.
Pose3 startAlignment(const Pose3& est_first, const Pose3& gt_first);

}  // namespace legslam::eval
