// The paper's mechanism on a small graph: a LiDAR lane with a per-step z bias is pulled back to the
// true elevation by the kinematic lane, while x and y stay where the LiDAR put them.
#include <gtest/gtest.h>

#include <cmath>

#include "legslam/core/backend/smoother.hpp"
#include "legslam/core/kinematic/kinematic_lane.hpp"

namespace legslam {
namespace {

constexpr int kSteps = 40;
constexpr double kZBias = 0.05;     // m per keyframe step: the LiDAR lane climbs 2 m over 40 m
constexpr double kLegScale = 1.05;  // leg odometry over-reports distance by 5%

const Vector6d kLidarSigmas = (Vector6d() << 0.002, 0.002, 0.002, 0.02, 0.02, 0.02).finished();
const Vector6d kLegSigmas = (Vector6d() << 0.01, 0.01, 0.02, 0.05, 0.05, 0.01).finished();
const Vector6d kCouplingSigmas = (Vector6d() << 1.0, 1.0, 1.0, 10.0, 10.0, 0.02).finished();

struct Lanes {
  bool kinematic = true;
  bool serial = false;
  CouplingFrame frame = CouplingFrame::kBody;
  Vector6d coupling = kCouplingSigmas;
  bool climb = false;  ///< the LiDAR steps' climb bias as a state (Smoother::addLidarClimb)
};

std::vector<Pose3> solve(const Lanes& lanes, bool window_only = false, double* last_climb = nullptr) {
  SmootherConfig cfg;
  cfg.window_keyframes = 10;
  cfg.final_iterations = 100;
  Smoother s(cfg);
  const Pose3 step_lidar(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1.0, 0.0, kZBias));
  const Pose3 step_leg(Eigen::Quaterniond::Identity(), Eigen::Vector3d(kLegScale, 0.0, 0.0));
  Pose3 x;  // dead-reckoned LiDAR lane: the initial guess
  for (int k = 0; k < kSteps; ++k) {
    if (k > 0) x = x * step_lidar;
    s.addKeyframe(k, x, Eigen::Vector3d::Zero(), ImuBias());
    if (k == 0) s.addPosePrior(0, Pose3(), Vector6d::Constant(1e-4));
    if (lanes.climb) s.addLidarClimb(k, 0.1, 0.001);
    if (k > 0 && lanes.climb) {
      s.addClimbingLidarOdometry(k - 1, k, step_lidar, Matrix6d(kLidarSigmas.cwiseInverse().asDiagonal()));
    } else if (k > 0) {
      s.addLidarOdometry(k - 1, k, step_lidar, kLidarSigmas);
    }
    if (lanes.serial && k > 0) s.addLegOdometry(k - 1, k, step_leg, kLegSigmas, true);
    if (lanes.kinematic) {
      s.addKinematicNode(k, x, kKinematicGaugeSigmas);
      s.addCoupling(k, lanes.frame, lanes.coupling);
      s.addElevationPrior(k, 0.0, 0.05);
      if (k > 0) s.addLegOdometry(k - 1, k, step_leg, kLegSigmas, false);
    }
    if (window_only) s.optimizeWindow();
  }
  if (!window_only) s.optimizeAll();
  if (last_climb) *last_climb = s.lidarClimb(kSteps - 1);
  std::vector<Pose3> out;
  for (int k = 0; k < kSteps; ++k) out.push_back(s.pose(k));
  return out;
}

double maxAbsZ(const std::vector<Pose3>& poses) {
  double m = 0;
  for (const Pose3& p : poses) m = std::max(m, std::abs(p.t.z()));
  return m;
}

TEST(SmootherLanes, BaselineKeepsTheLidarBias) {
  const auto poses = solve({false, false});
  EXPECT_NEAR(poses.back().t.z(), kZBias * (kSteps - 1), 1e-3);
}

TEST(SmootherLanes, ParallelLanePullsZBackAndKeepsXY) {
  for (CouplingFrame frame : {CouplingFrame::kBody, CouplingFrame::kWorld}) {
    const auto poses = solve({true, false, frame});
    EXPECT_LT(maxAbsZ(poses), 0.15) << "frame " << static_cast<int>(frame);
    for (int k = 0; k < kSteps; ++k) {
      // The LiDAR's step length (sqrt(1 + bias^2) once its climb is levelled), not the leg odometry's 1.05.
      EXPECT_NEAR(poses[k].t.x(), k * std::hypot(1.0, kZBias), 0.01) << k;
      EXPECT_NEAR(poses[k].t.y(), 0.0, 0.01) << k;
    }
  }
}

TEST(SmootherLanes, FixedLagWindowAlsoCorrectsZ) {
  // World-frame z (the default), and body-frame z with the rotation coupled tightly. With the paper's loose
  // body-frame rotation sigma the problem has cheaper minima where the kinematic lane rolls and slides
  // sideways so that its body-frame z agrees while x_k climbs: the window, which remembers the past through
  // its marginal prior, finds one (max |z| ~1.5 m), so that variant is not asserted here (docs/results.md compares the frames).
  const Vector6d tight_rotation = (Vector6d() << 0.02, 0.02, 0.02, 10.0, 10.0, 0.02).finished();
  const auto world = solve({true, false, CouplingFrame::kWorld}, /*window_only=*/true);
  EXPECT_LT(maxAbsZ(world), 0.15);
  const auto body = solve({true, false, CouplingFrame::kBody, tight_rotation}, /*window_only=*/true);
  EXPECT_LT(maxAbsZ(body), 0.2);
}

double maxAbsPitchDeg(const std::vector<Pose3>& poses) {
  double m = 0;
  for (const Pose3& p : poses) m = std::max(m, std::abs(rpyFromRotation(p.R()).y()) * 180.0 / M_PI);
  return m;
}

TEST(SmootherLanes, ClimbStateTakesTheLidarBiasInsteadOfAPitch) {
  // Without the climb state the only way to keep z and the LiDAR's climbing steps is to pitch the lane
  // (atan 0.05 = 2.9 deg here); with it the lane stays level, the climb is the state, and x is the LiDAR's
  // horizontal step. Whole graph and fixed-lag window (which marginalizes the climb states too).
  const auto pitched = solve({true, false, CouplingFrame::kWorld});
  EXPECT_GT(maxAbsPitchDeg(pitched), 1.0);
  for (bool window_only : {false, true}) {
    double climb = 0;
    const auto level = solve({true, false, CouplingFrame::kWorld, kCouplingSigmas, true}, window_only, &climb);
    EXPECT_LT(maxAbsZ(level), 0.1) << window_only;
    EXPECT_LT(maxAbsPitchDeg(level), 0.1) << window_only;
    EXPECT_NEAR(climb, kZBias, 0.005) << window_only;
    for (int k = 0; k < kSteps; ++k) EXPECT_NEAR(level[k].t.x(), k * 1.0, 0.01) << k;
  }
}

/// Heading (rad) of the LiDAR lane's last node after a fixed-lag run in which the LiDAR walks straight and the
/// leg odometry turns `leg_yaw` per step (a heading drift of the odometry), coupled in the world frame with
/// `coupling`. The LiDAR's yaw is loose (0.05 rad per step), as over a long route without revisits.
double headingAfterTurningLegs(const Vector6d& coupling, double leg_yaw) {
  SmootherConfig cfg;
  cfg.window_keyframes = 10;
  Smoother s(cfg);
  const Vector6d lidar = (Vector6d() << 0.002, 0.002, 0.05, 0.02, 0.02, 0.02).finished();
  const Pose3 step_lidar(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1.0, 0.0, 0.0));
  const Pose3 step_leg(Eigen::Quaterniond(Eigen::AngleAxisd(leg_yaw, Eigen::Vector3d::UnitZ())),
                       Eigen::Vector3d(1.0, 0.0, 0.0));
  const Vector6d& gauge = kKinematicGaugeSigmas;
  Pose3 x, y;
  for (int k = 0; k < 300; ++k) {
    if (k > 0) x = x * step_lidar, y = y * step_leg;
    s.addKeyframe(k, x, Eigen::Vector3d::Zero(), ImuBias());
    if (k == 0) s.addPosePrior(0, Pose3(), Vector6d::Constant(1e-4));
    if (k > 0) s.addLidarOdometry(k - 1, k, step_lidar, lidar);
    s.addKinematicNode(k, y, gauge);
    s.addCoupling(k, CouplingFrame::kWorld, coupling);
    s.addElevationPrior(k, 0.0, 0.05);
    if (k > 0) s.addLegOdometry(k - 1, k, step_leg, kLegSigmas, false);
    s.optimizeWindow();
  }
  return rpyFromRotation(s.pose(299).R()).z();
}

TEST(SmootherLanes, WorldCouplingLeavesTheHeadingToTheLidar) {
  // The odometry's heading drifts (0.3 deg per step) and the LiDAR walks straight: only world z couples, so
  // the LiDAR lane keeps its heading. Coupling the horizontal axes at all, however loosely (10 rad, 1000 m),
  // let the window turn it, solve after solve, towards the legs' path (here 23 deg over 300 steps; 15 deg over
  // a 4 km simulated street, docs/kinematic_lane.md).
  const double turn = 0.3 * M_PI / 180.0;
  const Vector6d z_only = (Vector6d() << kUncoupled, kUncoupled, kUncoupled, kUncoupled, kUncoupled, 0.02).finished();
  const Vector6d loose = (Vector6d() << 10, 10, 10, 1000, 1000, 0.02).finished();
  const double kept = headingAfterTurningLegs(z_only, turn);
  const double turned = headingAfterTurningLegs(loose, turn);
  EXPECT_LT(std::abs(kept), 1e-6);
  EXPECT_GT(std::abs(turned), 0.1);  // 0.41 rad (23 deg) measured
}

TEST(SmootherLanes, SerialDesignDistortsHorizontalMotion) {
  // Serial: leg odometry on the same node pair as the LiDAR factors fights them in x (the paper's finding
  // that it "introduces conflicting horizontal information").
  const auto serial = solve({false, true});
  const auto parallel = solve({true, false});
  EXPECT_GT(std::abs(serial.back().t.x() - (kSteps - 1)), std::abs(parallel.back().t.x() - (kSteps - 1)));
}

}  // namespace
}  // namespace legslam
