#include "legslam/eval/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "legslam/core/error.hpp"
#include "legslam/eval/alignment.hpp"

namespace legslam::eval {
namespace {

// Shortest segments that still count for the drift: below this the division by the length only
// amplifies noise.
constexpr double kMinDriftSegmentM = 1e-6;
// Slack on the gap test: a 10 Hz ground truth printed as epoch seconds (resolution ~2e-7 s near 1.7e9)
// must not lose half of its intervals to a 0.1 s threshold.
constexpr double kGapToleranceS = 1e-6;

void checkIncreasingStamps(const Trajectory& traj, const std::string& name) {
  for (size_t i = 1; i < traj.size(); ++i) {
    if (!(traj[i].t > traj[i - 1].t)) {
      std::ostringstream msg;
      msg.precision(17);
      msg << name << ": pose " << i << " has stamp " << traj[i].t << ", not after the previous stamp "
          << traj[i - 1].t << " (expected strictly increasing stamps)";
      throw Error(msg.str());
    }
  }
}

double median(std::vector<double> values) {
  const size_t n = values.size();
  std::sort(values.begin(), values.end());
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

double pathLength(const Trajectory& traj) {
  double length = 0.0;
  for (size_t i = 1; i < traj.size(); ++i) length += (traj[i].pose.t - traj[i - 1].pose.t).norm();
  return length;
}

void setDiscrepancy(const Eigen::Vector3d& d, Metrics& m) {
  m.dz = std::abs(d.z());
  m.dxy = d.head<2>().norm();
}

// Mean drift over segments of at least segment_m of ground-truth path; see metrics.hpp.
void computeDrift(const Association& a, double segment_m, Metrics& m) {
  const Trajectory& est = a.estimate;
  const Trajectory& gt = a.ground_truth;
  const std::vector<double>& dist = a.gt_distance;
  const size_t n = est.size();
  auto segmentDrift = [&](size_t i, size_t j) {
    const Eigen::Vector3d rel_est = (est[i].pose.inverse() * est[j].pose).t;
    const Eigen::Vector3d rel_gt = (gt[i].pose.inverse() * gt[j].pose).t;
    return 100.0 * (rel_est - rel_gt).norm() / (dist[j] - dist[i]);
  };
  double drift_sum = 0.0, length_sum = 0.0;
  size_t segments = 0;
  size_t j = 0;
  for (size_t i = 0; i < n; ++i) {
    j = std::max(j, i + 1);
    while (j < n && dist[j] - dist[i] < segment_m) ++j;
    if (j >= n) break;  // later starts cannot reach the segment length either
    drift_sum += segmentDrift(i, j);
    length_sum += dist[j] - dist[i];
    ++segments;
  }
  if (segments == 0 && dist[n - 1] - dist[0] > kMinDriftSegmentM) {
    // Shorter run than one segment: the full-length segment, scaled to 100 m.
    drift_sum = segmentDrift(0, n - 1);
    length_sum = dist[n - 1] - dist[0];
    segments = 1;
  }
  m.rpe_segments = segments;
  if (segments > 0) {
    m.rpe_per_100m = drift_sum / static_cast<double>(segments);
    m.rpe_segment_length_m = length_sum / static_cast<double>(segments);
  }
}

}  // namespace

Association associate(const Trajectory& est, const Trajectory& gt, const EvalOptions& options) {
  checkIncreasingStamps(est, options.estimate_name);
  checkIncreasingStamps(gt, options.ground_truth_name);
  Association a;
  if (gt.empty()) {
    a.skipped_outside = est.size();
    return a;
  }
  // Path length along the raw ground truth up to each of its poses.
  std::vector<double> cumulative(gt.size(), 0.0);
  for (size_t k = 1; k < gt.size(); ++k)
    cumulative[k] = cumulative[k - 1] + (gt[k].pose.t - gt[k - 1].pose.t).norm();

  for (const StampedPose& e : est) {
    const auto after =
        std::upper_bound(gt.begin(), gt.end(), e.t, [](double t, const StampedPose& g) { return t < g.t; });
    if (after == gt.begin()) {
      ++a.skipped_outside;
      continue;
    }
    const size_t k = static_cast<size_t>(after - gt.begin()) - 1;  // gt[k].t <= e.t
    Pose3 gt_pose;
    double distance = cumulative[k];
    if (gt[k].t == e.t) {
      gt_pose = gt[k].pose;
    } else if (k + 1 == gt.size()) {
      ++a.skipped_outside;
      continue;
    } else if (gt[k + 1].t - gt[k].t > options.max_time_gap + kGapToleranceS) {
      ++a.skipped_gap;
      continue;
    } else {
      const double s = (e.t - gt[k].t) / (gt[k + 1].t - gt[k].t);
      gt_pose = interpolate(gt[k].pose, gt[k + 1].pose, s);
      distance += s * (cumulative[k + 1] - cumulative[k]);
    }
    a.estimate.push_back(e);
    a.ground_truth.push_back({e.t, gt_pose});
    a.gt_distance.push_back(distance);
  }
  return a;
}

Metrics evaluateWithoutGroundTruth(const Trajectory& est, const EvalOptions& options) {
  checkIncreasingStamps(est, options.estimate_name);
  if (est.size() < 2) {
    throw Error(options.estimate_name + ": " + std::to_string(est.size()) +
                " poses (expected at least 2 to evaluate)");
  }
  Metrics m;
  m.has_ground_truth = false;
  m.estimate_poses = est.size();
  setDiscrepancy(est.back().pose.t - est.front().pose.t, m);
  m.path_length_m = pathLength(est);
  m.duration_s = est.back().t - est.front().t;
  return m;
}

Metrics evaluate(const Trajectory& est, const Trajectory& gt, const EvalOptions& options) {
  if (gt.empty()) return evaluateWithoutGroundTruth(est, options);
  const Association a = associate(est, gt, options);
  const size_t n = a.estimate.size();
  if (n < 2) {
    std::ostringstream msg;
    msg.precision(17);
    msg << "only " << n << " of " << est.size() << " poses of " << options.estimate_name
        << " could be matched to " << options.ground_truth_name << " (" << a.skipped_outside
        << " outside its time span [" << gt.front().t << ", " << gt.back().t << "], " << a.skipped_gap
        << " across gaps longer than " << options.max_time_gap << " s); expected at least 2";
    throw Error(msg.str());
  }
  Metrics m;
  m.has_ground_truth = true;
  m.estimate_poses = est.size();
  m.matched = n;
  m.skipped_outside = a.skipped_outside;
  m.skipped_gap = a.skipped_gap;
  m.duration_s = a.estimate.back().t - a.estimate.front().t;
  m.path_length_m = a.gt_distance.back() - a.gt_distance.front();

  // Start alignment (translation + yaw): end-point discrepancy and elevation error along the run.
  const Pose3 start = startAlignment(a.estimate.front().pose, a.ground_truth.front().pose);
  setDiscrepancy(start * a.estimate.back().pose.t - a.ground_truth.back().pose.t, m);
  m.max_abs_dz = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double z_est = (start * a.estimate[i].pose.t).z();
    m.max_abs_dz = std::max(m.max_abs_dz, std::abs(z_est - a.ground_truth[i].pose.t.z()));
  }

  // ATE after the SE(3) Umeyama alignment of all matched positions.
  std::vector<Eigen::Vector3d> est_positions(n), gt_positions(n);
  for (size_t i = 0; i < n; ++i) {
    est_positions[i] = a.estimate[i].pose.t;
    gt_positions[i] = a.ground_truth[i].pose.t;
  }
  const Pose3 umeyama = umeyamaAlignment(est_positions, gt_positions);
  std::vector<double> errors(n);
  double squared_sum = 0.0, sum = 0.0;
  for (size_t i = 0; i < n; ++i) {
    errors[i] = (umeyama * est_positions[i] - gt_positions[i]).norm();
    squared_sum += errors[i] * errors[i];
    sum += errors[i];
  }
  m.ate_rmse = std::sqrt(squared_sum / static_cast<double>(n));
  m.ate_mean = sum / static_cast<double>(n);
  m.ate_median = median(errors);
  m.ate_max = *std::max_element(errors.begin(), errors.end());

  computeDrift(a, options.rpe_segment_m, m);
  return m;
}

}  // namespace legslam::eval
