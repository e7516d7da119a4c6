#pragma once
// GNSS positions as factors on the LiDAR lane (LIO-SAM's GPS factor): fixes are buffered, the one nearest a
// keyframe's time is paired with it when it passes the gates, and once enough path has been travelled with
// fixes the ENU frame is aligned to the map (yaw and translation, refitted at every new factor and read by
// every GNSS factor through a shared T_world_enu).
#include <deque>
#include <memory>
#include <utility>
#include <vector>

#include "legslam/core/backend/smoother.hpp"
#include "legslam/core/estimator/estimator.hpp"

namespace legslam {

class GnssAnchor {
 public:
  GnssAnchor(const GnssConfig& config, const Eigen::Vector3d& base_gnss) : config_(config), base_gnss_(base_gnss) {}

  /// Buffers a fix; one not after the previous is dropped. Counts it in diag.gnss_fixes.
  void add(const GnssPosition& fix, EstimatorDiagnostics& diag);

  /// Gives keyframe k (time t, path_length[k] m travelled) the fix nearest in time, when one passes the gates.
  void addKeyframe(Smoother& smoother, int k, double t, const std::vector<double>& path_length,
                   EstimatorDiagnostics& diag);

 private:
  Eigen::Vector3d antennaAt(const Smoother& smoother, int k) const { return smoother.pose(k) * base_gnss_; }
  void fitEnuAlignment(const Smoother& smoother);

  GnssConfig config_;
  Eigen::Vector3d base_gnss_;
  std::deque<GnssPosition> fixes_;
  std::vector<std::pair<GnssPosition, int>> pairs_;  ///< fixes given to keyframes
  std::shared_ptr<Pose3> T_world_enu_ = std::make_shared<Pose3>();
};

}  // namespace legslam
