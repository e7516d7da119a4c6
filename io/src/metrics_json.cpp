#include "legslam/io/metrics_json.hpp"

#include <cmath>

namespace legslam::io {
namespace {

nlohmann::json numberOrNull(double value) { return std::isfinite(value) ? nlohmann::json(value) : nullptr; }

}  // namespace

nlohmann::json metricsToJson(const eval::Metrics& m) {
  nlohmann::json j;
  j["has_ground_truth"] = m.has_ground_truth;
  j["estimate_poses"] = m.estimate_poses;
  j["matched"] = m.matched;
  j["skipped_outside"] = m.skipped_outside;
  j["skipped_gap"] = m.skipped_gap;
  j["dz"] = numberOrNull(m.dz);
  j["dxy"] = numberOrNull(m.dxy);
  j["max_abs_dz"] = numberOrNull(m.max_abs_dz);
  j["ate_rmse"] = numberOrNull(m.ate_rmse);
  j["ate_mean"] = numberOrNull(m.ate_mean);
  j["ate_median"] = numberOrNull(m.ate_median);
  j["ate_max"] = numberOrNull(m.ate_max);
  j["rpe_per_100m"] = numberOrNull(m.rpe_per_100m);
  j["rpe_segments"] = m.rpe_segments;
  j["rpe_segment_length_m"] = numberOrNull(m.rpe_segment_length_m);
  j["path_length_m"] = numberOrNull(m.path_length_m);
  j["duration_s"] = numberOrNull(m.duration_s);
  return j;
}

}  // namespace legslam::io
