#pragma once
// Trajectory metrics: loop-closure discrepancy, elevation error, ATE and drift per distance.
// Header compiles as C++17 (io includes it).
//
// Definitions (all after associating estimate and ground truth by time, see associate()):
// - Start alignment: the estimate is moved by translation + yaw only (startAlignment) so that its first
//   matched pose has the ground truth's position and yaw. Roll and pitch are never aligned.
// - dz, dxy: d = p_est_end - p_gt_end after start alignment; dz = |d_z|, dxy = |(d_x, d_y)|.
//   Without ground truth d is the estimate's own start-to-end displacement (the run returned to its start).
// - max_abs_dz: max_i |z_est_i - z_gt_i| after start alignment.
// - ATE: per-pose position error after the SE(3) Umeyama alignment (no scale) of all matched estimate
//   positions onto the ground truth, as evo's APE (translation part, --align); rmse/mean/median/max.
// - RPE (drift per distance): for every matched pose i, j is the first matched pose whose ground-truth path
//   length from i is >= rpe_segment_m. The segment error is the translation of
//   (G_i^-1 G_j)^-1 (P_i^-1 P_j), whose norm equals |t(P_i^-1 P_j) - t(G_i^-1 G_j)|; it is divided by
//   the segment's ground-truth path length and multiplied by 100, giving metres per 100 m (= percent).
//   rpe_per_100m is the mean over all segments. When the matched run is shorter than rpe_segment_m, the
//   one full-length segment (first to last matched pose) is used the same way, scaled to 100 m;
//   rpe_segments then is 1 and rpe_segment_length_m tells its real length.
// - path_length_m: the ground truth's path length over the matched time span, measured along the raw
//   ground-truth poses (not only at the estimate stamps); without ground truth, the estimate's.
// Values that are undefined (e.g. ATE without ground truth, RPE of a run that does not move) are NaN;
// metricsToJson writes them as null.
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "legslam/core/measurements.hpp"

namespace legslam::eval {

/// Evaluation settings. Defaults are what `legslam eval` and `legslam run` use.
struct EvalOptions {
  /// An estimate stamp between two ground-truth poses further apart than this (s, plus 1 us of slack
  /// for rounded stamps) is skipped rather than interpolated across the gap.
  double max_time_gap = 0.1;
  /// Nominal segment length for the RPE drift, metres of ground-truth path.
  double rpe_segment_m = 100.0;
  /// Names used in error messages (the CLI passes the file names).
  std::string estimate_name = "estimate";
  std::string ground_truth_name = "ground truth";
};

struct Metrics {
  static constexpr double kUndefined = std::numeric_limits<double>::quiet_NaN();

  bool has_ground_truth = false;
  size_t estimate_poses = 0;                 ///< poses in the estimate as given
  size_t matched = 0;                        ///< estimate poses with an interpolated ground-truth partner
  size_t skipped_outside = 0;                ///< estimate stamps outside the ground-truth time span
  size_t skipped_gap = 0;                    ///< estimate stamps inside a ground-truth gap > max_time_gap
  double dz = kUndefined;                    ///< |d_z| of the end-point discrepancy, m
  double dxy = kUndefined;                   ///< horizontal norm of the end-point discrepancy, m
  double max_abs_dz = kUndefined;            ///< max |z_est - z_gt| after start alignment, m
  double ate_rmse = kUndefined;              ///< m
  double ate_mean = kUndefined;              ///< m
  double ate_median = kUndefined;            ///< m
  double ate_max = kUndefined;               ///< m
  double rpe_per_100m = kUndefined;          ///< mean translation drift, m per 100 m of path
  size_t rpe_segments = 0;                   ///< segments averaged in rpe_per_100m
  double rpe_segment_length_m = kUndefined;  ///< mean ground-truth length of those segments, m
  double path_length_m = kUndefined;         ///< m
  double duration_s = kUndefined;            ///< time span of the evaluated poses, s
};

/// Estimate poses paired with the ground truth interpolated at their stamps.
struct Association {
  Trajectory estimate;              ///< matched estimate poses (a subsequence of the input)
  Trajectory ground_truth;          ///< ground truth at the same stamps
  std::vector<double> gt_distance;  ///< ground-truth path length from gt.front() to each matched stamp, m
  size_t skipped_outside = 0;
  size_t skipped_gap = 0;
};

/// Pairs every estimate pose with the ground truth interpolated (Pose3 interpolate) at its stamp.
/// Stamps outside [gt.front().t, gt.back().t] or between two ground-truth poses further apart than
/// options.max_time_gap are skipped; a stamp equal to a ground-truth stamp needs no interpolation and is
/// never skipped. Both trajectories must have strictly increasing stamps (legslam::Error otherwise).
Association associate(const Trajectory& est, const Trajectory& gt, const EvalOptions& options = {});

/// All metrics of est against gt; an empty gt gives evaluateWithoutGroundTruth(est). Throws legslam::Error
/// naming both trajectories when fewer than 2 poses can be matched.
Metrics evaluate(const Trajectory& est, const Trajectory& gt, const EvalOptions& options = {});

/// Metrics that need no ground truth: dz, dxy (start-to-end displacement), path length, duration.
/// Throws legslam::Error when est has fewer than 2 poses.
Metrics evaluateWithoutGroundTruth(const Trajectory& est, const EvalOptions& options = {});

}  // namespace legslam::eval
