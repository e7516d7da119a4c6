#include "legslam/core/estimator/gnss_anchor.hpp"

#include <cmath>

namespace legslam {

void GnssAnchor::add(const GnssPosition& fix, EstimatorDiagnostics& diag) {
  ++diag.gnss_fixes;
  if (!fixes_.empty() && fix.t <= fixes_.back().t) return;  // out of order: dropped
  fixes_.push_back(fix);
}

/// Yaw and translation taking the ENU positions of the pairs onto the keyframes' antenna positions.
void GnssAnchor::fitEnuAlignment(const Smoother& smoother) {
  Eigen::Vector3d ce = Eigen::Vector3d::Zero(), cw = Eigen::Vector3d::Zero();
  for (const auto& [fix, k] : pairs_) {
    ce += fix.enu;
    cw += antennaAt(smoother, k);
  }
  ce /= static_cast<double>(pairs_.size());
  cw /= static_cast<double>(pairs_.size());
  double sin_sum = 0, cos_sum = 0;
  for (const auto& [fix, k] : pairs_) {
    const Eigen::Vector3d e = fix.enu - ce, w = antennaAt(smoother, k) - cw;
    sin_sum += e.x() * w.y() - e.y() * w.x();
    cos_sum += e.x() * w.x() + e.y() * w.y();
  }
  const Eigen::Quaterniond qz(Eigen::AngleAxisd(std::atan2(sin_sum, cos_sum), Eigen::Vector3d::UnitZ()));
  *T_world_enu_ = Pose3(qz, cw - qz * ce);
}

void GnssAnchor::addKeyframe(Smoother& smoother, int k, double t, const std::vector<double>& path_length,
                             EstimatorDiagnostics& diag) {
  while (fixes_.size() > 1 && fixes_[1].t <= t) fixes_.pop_front();  // keep the newest fix at or before t
  const GnssPosition* best = nullptr;
  for (const GnssPosition& f : fixes_) {
    if (std::abs(f.t - t) <= config_.max_time_diff && (!best || std::abs(f.t - t) < std::abs(best->t - t))) best = &f;
  }
  if (!best) return;
  if (std::max(best->covariance(0, 0), best->covariance(1, 1)) > config_.max_covariance) {
    ++diag.gnss_rejected_covariance;
    return;
  }
  if (!pairs_.empty() && (antennaAt(smoother, k) - antennaAt(smoother, pairs_.back().second)).norm() < config_.min_distance) {
    return;
  }
  pairs_.emplace_back(*best, k);
  const bool was_aligned = diag.gnss_aligned;
  if (!was_aligned &&
      (pairs_.size() < 3 || path_length[k] - path_length[pairs_.front().second] < config_.align_distance)) {
    return;
  }
  fitEnuAlignment(smoother);
  diag.gnss_aligned = true;
  const size_t first = was_aligned ? pairs_.size() - 1 : 0;
  for (size_t i = first; i < pairs_.size(); ++i) {
    const auto& [fix, kf] = pairs_[i];
    smoother.addGnss(kf, fix.enu, fix.covariance, T_world_enu_, base_gnss_, config_.use_elevation);
    ++diag.gnss_factors;
  }
}

}  // namespace legslam
