// ATE of ORB-SLAM against the ground truth of evo's ROS_example.bag, checked against an independent
// computation written here: own association (linear interpolation of positions) and Horn's closed-form
// quaternion alignment (the eigenvector of the 4x4 matrix N), instead of legslam's SVD-based Umeyama.
//
// Published number: neither evo's README (which shows `evo_ape bag ROS_example.bag groundtruth ORB-SLAM
// --align` only as a plot), nor its wiki, nor its tests (test/data/res_files/orb_ape.zip holds results but
// is a binary archive we could not read) publish the APE RMSE for this data that we could find, so there is
// no published value to assert against. The independent computation is the oracle.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "legslam/eval/metrics.hpp"
#include "legslam/io/bag_reader.hpp"

namespace legslam::eval {
namespace {

const std::string kBag = std::string(LEGSLAM_DATA_DIR) + "/rosbag/ROS_example.bag";

struct PositionPairs {
  std::vector<Eigen::Vector3d> est, gt;
};

// Ground-truth position linearly interpolated at each estimate stamp; a stamp outside the ground truth or
// between two ground-truth stamps more than max_gap apart is left out. Plain linear scan, no bisection.
PositionPairs interpolatePositions(const Trajectory& est, const Trajectory& gt, double max_gap) {
  PositionPairs pairs;
  size_t k = 0;
  for (const auto& e : est) {
    while (k + 1 < gt.size() && gt[k + 1].t <= e.t) ++k;
    if (e.t < gt.front().t || e.t > gt.back().t) continue;
    Eigen::Vector3d p;
    if (gt[k].t == e.t) {
      p = gt[k].pose.t;
    } else {
      const double dt = gt[k + 1].t - gt[k].t;
      if (dt > max_gap + 1e-6) continue;
      const double w = (e.t - gt[k].t) / dt;
      p = gt[k].pose.t + w * (gt[k + 1].pose.t - gt[k].pose.t);
    }
    pairs.est.push_back(e.pose.t);
    pairs.gt.push_back(p);
  }
  return pairs;
}

// Nearest ground-truth stamp within max_diff for each estimate stamp, as evo's default synchronization
// (max. time difference 0.01 s) pairs poses.
PositionPairs nearestPositions(const Trajectory& est, const Trajectory& gt, double max_diff) {
  PositionPairs pairs;
  for (const auto& e : est) {
    const auto it =
        std::lower_bound(gt.begin(), gt.end(), e.t, [](const StampedPose& g, double t) { return g.t < t; });
    const StampedPose* best = nullptr;
    if (it != gt.end()) best = &*it;
    if (it != gt.begin() && (best == nullptr || e.t - (it - 1)->t < best->t - e.t)) best = &*(it - 1);
    if (best != nullptr && std::abs(best->t - e.t) <= max_diff) {
      pairs.est.push_back(e.pose.t);
      pairs.gt.push_back(best->pose.t);
    }
  }
  return pairs;
}

// Horn (1987), closed-form absolute orientation with unit quaternions: the rotation is the eigenvector of
// the largest eigenvalue of the symmetric 4x4 matrix N built from the cross-covariance of the centred sets.
// Returns the RMSE of |R est + t - gt|.
double hornRmse(const PositionPairs& pairs) {
  const size_t n = pairs.est.size();
  Eigen::Vector3d mean_est = Eigen::Vector3d::Zero(), mean_gt = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    mean_est += pairs.est[i];
    mean_gt += pairs.gt[i];
  }
  mean_est /= double(n);
  mean_gt /= double(n);
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();  // M(a, b) = sum est_a * gt_b
  for (size_t i = 0; i < n; ++i) M += (pairs.est[i] - mean_est) * (pairs.gt[i] - mean_gt).transpose();
  const double Sxx = M(0, 0), Sxy = M(0, 1), Sxz = M(0, 2), Syx = M(1, 0), Syy = M(1, 1), Syz = M(1, 2),
               Szx = M(2, 0), Szy = M(2, 1), Szz = M(2, 2);
  Eigen::Matrix4d N;
  N << Sxx + Syy + Szz, Syz - Szy, Szx - Sxz, Sxy - Syx,  //
      Syz - Szy, Sxx - Syy - Szz, Sxy + Syx, Szx + Sxz,   //
      Szx - Sxz, Sxy + Syx, -Sxx + Syy - Szz, Syz + Szy,  //
      Sxy - Syx, Szx + Sxz, Syz + Szy, -Sxx - Syy + Szz;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> solver(N);
  const Eigen::Vector4d q = solver.eigenvectors().col(3);  // eigenvalues ascending
  const Eigen::Quaterniond rotation(q(0), q(1), q(2), q(3));
  const Eigen::Matrix3d R = rotation.normalized().toRotationMatrix();
  const Eigen::Vector3d t = mean_gt - R * mean_est;
  double sq = 0.0;
  for (size_t i = 0; i < n; ++i) sq += (R * pairs.est[i] + t - pairs.gt[i]).squaredNorm();
  return std::sqrt(sq / double(n));
}

// Ground-truth pose (position linear, rotation slerp) at stamp t, with gt[k].t <= t < gt[k + 1].t.
Pose3 gtAt(const Trajectory& gt, size_t k, double t) {
  if (gt[k].t == t || k + 1 == gt.size()) return gt[k].pose;
  const double w = (t - gt[k].t) / (gt[k + 1].t - gt[k].t);
  return Pose3(gt[k].pose.q.slerp(w, gt[k + 1].pose.q), (1 - w) * gt[k].pose.t + w * gt[k + 1].pose.t);
}

double yawFromQuaternion(const Eigen::Quaterniond& q) {
  return std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()), 1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
}

class RosExampleBag : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    gt_ = new Trajectory(io::readPoseTopic(kBag, "groundtruth"));
    est_ = new Trajectory(io::readPoseTopic(kBag, "ORB-SLAM"));
  }
  static void TearDownTestSuite() {
    delete gt_;
    delete est_;
  }
  static Trajectory* gt_;
  static Trajectory* est_;
};
Trajectory* RosExampleBag::gt_ = nullptr;
Trajectory* RosExampleBag::est_ = nullptr;

TEST_F(RosExampleBag, AteOfOrbSlamMatchesHornsMethod) {
  const Trajectory& gt = *gt_;
  const Trajectory& est = *est_;
  ASSERT_GT(gt.size(), 1000u);
  ASSERT_GT(est.size(), 100u);

  const Metrics m = evaluate(est, gt);
  const PositionPairs interpolated = interpolatePositions(est, gt, EvalOptions{}.max_time_gap);
  const double horn = hornRmse(interpolated);
  std::printf("gt %zu poses, est %zu poses; matched %zu (outside %zu, gap %zu)\n", gt.size(), est.size(),
              m.matched, m.skipped_outside, m.skipped_gap);
  std::printf("ATE rmse %.9f (Horn %.9f) mean %.6f median %.6f max %.6f\n", m.ate_rmse, horn, m.ate_mean,
              m.ate_median, m.ate_max);
  EXPECT_EQ(m.matched, interpolated.est.size());
  EXPECT_GT(m.matched, est.size() / 2);
  EXPECT_NEAR(m.ate_rmse, horn, 1e-9 * horn);
  EXPECT_LE(m.ate_mean, m.ate_rmse);
  EXPECT_LE(m.ate_rmse, m.ate_max);

  // evo pairs nearest stamps within 0.01 s instead of interpolating; the poses it compares are at most
  // 0.01 s of motion away from ours, so its APE RMSE must come out within 1 % of ours.
  const PositionPairs nearest = nearestPositions(est, gt, 0.01);
  const double horn_nearest = hornRmse(nearest);
  std::printf("evo-style nearest-stamp association: %zu pairs, APE rmse %.6f\n", nearest.est.size(),
              horn_nearest);
  EXPECT_GT(nearest.est.size(), 1000u);
  EXPECT_NEAR(m.ate_rmse, horn_nearest, 0.01 * horn_nearest);
}

TEST_F(RosExampleBag, ElevationDiscrepancyPathAndDriftMatchDirectComputation) {
  const Trajectory& gt = *gt_;
  const Trajectory& est = *est_;
  const Metrics m = evaluate(est, gt);
  const Association a = associate(est, gt);
  ASSERT_EQ(a.estimate.size(), m.matched);
  const size_t n = a.estimate.size();
  const double t0 = a.estimate.front().t, t1 = a.estimate.back().t;

  // Ground truth at the matched stamps, and its raw path length between consecutive matched stamps,
  // in one forward pass over gt.
  std::vector<Pose3> gt_at(n);
  std::vector<double> step_length(n, 0.0);
  size_t k = 0;
  for (size_t i = 0; i < n; ++i) {
    const double t = a.estimate[i].t;
    Eigen::Vector3d p = i > 0 ? gt_at[i - 1].t : Eigen::Vector3d::Zero();
    while (k + 1 < gt.size() && gt[k + 1].t <= t) {
      ++k;
      if (i > 0 && gt[k].t > a.estimate[i - 1].t) {
        step_length[i] += (gt[k].pose.t - p).norm();
        p = gt[k].pose.t;
      }
    }
    gt_at[i] = gtAt(gt, k, t);
    if (i > 0) step_length[i] += (gt_at[i].t - p).norm();
  }

  for (size_t i = 0; i < n; ++i) {
    ASSERT_LT((a.ground_truth[i].pose.t - gt_at[i].t).norm(), 1e-9) << i;
    ASSERT_LT(a.ground_truth[i].pose.q.angularDistance(gt_at[i].q), 1e-9) << i;
  }

  // A yaw about z leaves z alone, so the start-aligned z error is a difference of z displacements.
  const Pose3 g0 = gt_at.front(), g1 = gt_at.back();
  const Pose3& e0 = a.estimate.front().pose;
  double max_dz = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double dz = (a.estimate[i].pose.t.z() - e0.t.z()) - (gt_at[i].t.z() - g0.t.z());
    max_dz = std::max(max_dz, std::abs(dz));
  }
  const Pose3& e1 = a.estimate.back().pose;
  EXPECT_NEAR(m.max_abs_dz, max_dz, 1e-9);
  EXPECT_NEAR(m.dz, std::abs((e1.t.z() - e0.t.z()) - (g1.t.z() - g0.t.z())), 1e-9);
  const Eigen::Matrix3d yaw =
      Eigen::AngleAxisd(yawFromQuaternion(g0.q) - yawFromQuaternion(e0.q), Eigen::Vector3d::UnitZ()).matrix();
  const Eigen::Vector3d d = yaw * (e1.t - e0.t) - (g1.t - g0.t);
  EXPECT_NEAR(m.dxy, d.head<2>().norm(), 1e-9);

  // Path length along the raw ground truth between the first and the last matched stamp.
  double path = 0.0;
  for (double l : step_length) path += l;
  EXPECT_NEAR(m.path_length_m, path, 1e-9 * path);
  EXPECT_NEAR(m.duration_s, t1 - t0, 1e-9);

  // Drift per 100 m by brute force: from every matched pose, walk forward until 100 m of ground-truth path.
  ASSERT_GT(path, 200.0);  // long enough for real 100 m segments
  double drift_sum = 0.0;
  size_t segments = 0;
  for (size_t i = 0; i < n; ++i) {
    double length = 0.0;
    size_t j = i;
    while (j + 1 < n && length < 100.0) length += step_length[++j];
    if (length < 100.0) break;
    const Eigen::Vector3d rel_est = (a.estimate[i].pose.inverse() * a.estimate[j].pose).t;
    const Eigen::Vector3d rel_gt = (gt_at[i].inverse() * gt_at[j]).t;
    drift_sum += 100.0 * (rel_est - rel_gt).norm() / length;  // length of this segment
    ++segments;
  }
  std::printf("dz %.4f dxy %.4f max|dz| %.4f path %.3f m drift %.4f m/100 m over %zu segments\n", m.dz, m.dxy,
              m.max_abs_dz, m.path_length_m, m.rpe_per_100m, m.rpe_segments);
  ASSERT_GT(segments, 100u);
  EXPECT_EQ(m.rpe_segments, segments);
  EXPECT_NEAR(m.rpe_per_100m, drift_sum / double(segments), 1e-6);
}

}  // namespace
}  // namespace legslam::eval
