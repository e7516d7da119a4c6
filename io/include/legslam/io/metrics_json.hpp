#pragma once
// The metrics object of summary.json and of `legslam eval --json`. Keys are stable (scripts read them):
// dz, dxy, ate_rmse, rpe_per_100m, max_abs_dz, path_length_m, plus has_ground_truth, estimate_poses,
// matched, skipped_outside, skipped_gap, ate_mean, ate_median, ate_max, rpe_segments,
// rpe_segment_length_m, duration_s. Undefined values (NaN in eval::Metrics) are null, never NaN.
#include <nlohmann/json.hpp>

#include "legslam/eval/metrics.hpp"

namespace legslam::io {

nlohmann::json metricsToJson(const eval::Metrics& metrics);

}  // namespace legslam::io
