// The kinematic lane against a constructed truth: a robot walks two laps of a 20 m square on flat ground
// (z = 0). Its gait controller reports roll/pitch off by a body-fixed tilt e and its contact chain climbs by
// that tilt times the distance walked; the LiDAR lane's attitude is off by a world-fixed map tilt w. The lane
// must find e (apart from w), and its elevation must stay at the true z = 0 where the uncorrected chain climbs.
#include <gtest/gtest.h>

#include <iostream>

#include <cmath>
#include <random>

#include "legslam/core/backend/smoother.hpp"
#include "legslam/core/kinematic/kinematic_lane.hpp"
#include "legslam/core/kinematic/odometry_tilt.hpp"

namespace legslam {
namespace {

constexpr double kDeg = M_PI / 180.0;
const Eigen::Vector2d kTilt(0.10 * kDeg, 0.20 * kDeg);      // the controller's roll/pitch bias
const Eigen::Vector2d kMapTilt(0.08 * kDeg, -0.12 * kDeg);  // the LiDAR lane's map tilt (world x, y)

struct Truth {
  Eigen::Vector3d p;
  double yaw;
};

/// 1 m/s around a 20 m square, turning in place at the corners (yaw jumps by 90 deg).
Truth truthAt(double t) {
  const double s = std::fmod(t, 80.0);
  const int side = static_cast<int>(s / 20.0);
  const double u = s - 20.0 * side;
  const Eigen::Vector2d corners[4] = {{0, 0}, {20, 0}, {20, 20}, {0, 20}};
  const double yaw = side * M_PI / 2;
  const Eigen::Vector2d xy = corners[side] + u * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
  return {Eigen::Vector3d(xy.x(), xy.y(), 0.0), yaw};
}

Eigen::Quaterniond yawRollPitch(double yaw, double roll, double pitch) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
}

struct Result {
  KinematicLaneStats stats;
  double max_abs_z = 0;  // of the LiDAR lane after the final solve
  double end_z = 0;
  double max_abs_z_to_loop = 0;  // ... up to the loop's keyframe
  double max_abs_y = 0;  // of the kinematic lane (y_k) after the final solve
};

/// Revisits (on): after the loop every keyframe is also registered to the one a lap (loop_at keyframes)
/// before, as the revisit closer does on later laps, each registration off in z by bias + noise x N(0, 1).
struct Revisits {
  bool on = false;
  double bias = 0.0, noise = 0.0;  // m
};

/// loop_at >= 0: at that keyframe (back at the start) a loop closes to keyframe 0. duration: s of walking
/// (1 m/s, a lap is 80 s).
Result run(bool estimate_tilt, int loop_at = -1, const Revisits& rv = {}, double duration = 160.0) {
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss(0.0, 1.0);
  KinematicConfig kc;
  kc.tilt.estimate = estimate_tilt;
  KinematicLane lane(kc);
  // Controller odometry at 20 Hz, fed as it would arrive: the chain climbs by (e x d_body).z per sample.
  double chain_z = 0;
  Truth prev = truthAt(0);
  int sample = 0;
  auto feedOdometryUntil = [&](double t_end) {
    for (; sample / 20.0 <= t_end; ++sample) {
      const double t = sample / 20.0;
      const Truth tr = truthAt(t);
      const Eigen::Vector3d d_body = Eigen::AngleAxisd(-tr.yaw, Eigen::Vector3d::UnitZ()) * (tr.p - prev.p);
      chain_z += kTilt.x() * d_body.y() - kTilt.y() * d_body.x();
      prev = tr;
      LegOdometry odo;
      odo.t = t;
      odo.pose = Pose3(yawRollPitch(tr.yaw, kTilt.x(), kTilt.y()), Eigen::Vector3d(tr.p.x(), tr.p.y(), chain_z));
      lane.addOdometry(odo);
    }
  };
  SmootherConfig sc;
  sc.window_keyframes = 20;
  Smoother smoother(sc);
  const Eigen::Quaterniond map_tilt(Eigen::AngleAxisd(kMapTilt.norm(), Eigen::Vector3d(kMapTilt.x(), kMapTilt.y(), 0).normalized()));
  const Vector6d lidar_sigmas = (Vector6d() << 0.002, 0.002, 0.002, 0.02, 0.02, 0.02).finished();
  // The LiDAR lane climbs 1 cm per metre (its own drift), so the elevation must come from the legs; a
  // roll/pitch prior on every x_k stands in for the IMU's gravity, which carries the map tilt.
  const Vector6d gravity_sigmas = (Vector6d() << 1e-4, 1e-4, 10.0, 1e3, 1e3, 1e3).finished();
  Pose3 prev_x;
  for (int k = 0; k <= static_cast<int>(duration); ++k) {
    const double t = k;
    const Truth tr = truthAt(t);
    const Pose3 x(map_tilt * Eigen::Quaterniond(Eigen::AngleAxisd(tr.yaw, Eigen::Vector3d::UnitZ())),
                  tr.p + Eigen::Vector3d(0, 0, 0.01 * t));
    // As the estimator does, the new keyframe's guess is the LiDAR step from the solved previous one.
    const Pose3 guess = k == 0 ? x : smoother.pose(k - 1) * (prev_x.inverse() * x);
    smoother.addKeyframe(t, guess, Eigen::Vector3d::Zero(), ImuBias());
    if (k == 0) smoother.addPosePrior(0, x, Vector6d::Constant(1e-4));
    else smoother.addLidarOdometry(k - 1, k, prev_x.inverse() * x, lidar_sigmas);
    smoother.addPosePrior(k, x, gravity_sigmas);
    feedOdometryUntil(t + 0.5);
    lane.addKeyframe(smoother, k, t, /*registered=*/true);
    if (k == loop_at) {
      const Truth t0 = truthAt(0);
      const Pose3 x0(Eigen::Quaterniond(Eigen::AngleAxisd(t0.yaw, Eigen::Vector3d::UnitZ())), t0.p);
      const Pose3 xk(Eigen::Quaterniond(Eigen::AngleAxisd(tr.yaw, Eigen::Vector3d::UnitZ())), tr.p);
      smoother.addLoopClosure(0, k, x0.inverse() * xk, (Vector6d() << 0.01, 0.01, 0.01, 0.05, 0.05, 0.05).finished(), 3.0);
      lane.loopClosed(smoother, 0, k, x0.inverse() * xk);
    } else if (rv.on && loop_at > 0 && k > loop_at) {
      const int from = k - loop_at;
      const Truth tf = truthAt(from);
      const Pose3 xf(Eigen::Quaterniond(Eigen::AngleAxisd(tf.yaw, Eigen::Vector3d::UnitZ())), tf.p);
      const Pose3 xk(Eigen::Quaterniond(Eigen::AngleAxisd(tr.yaw, Eigen::Vector3d::UnitZ())), tr.p);
      Pose3 Z = xf.inverse() * xk;
      Z.t.z() += rv.bias + rv.noise * gauss(rng);
      lane.loopClosed(smoother, from, k, Z);
    }
    smoother.optimizeWindow();
    prev_x = x;
  }
  smoother.optimizeAll();
  Result r;
  r.stats = lane.stats();
  for (int k = 0; k < smoother.numKeyframes(); ++k) {
    r.max_abs_z = std::max(r.max_abs_z, std::abs(smoother.pose(k).t.z()));
    r.max_abs_y = std::max(r.max_abs_y, std::abs(smoother.kinematicPose(k).t.z()));
    if (k <= loop_at) r.max_abs_z_to_loop = std::max(r.max_abs_z_to_loop, std::abs(smoother.pose(k).t.z()));
  }
  r.end_z = smoother.pose(smoother.numKeyframes() - 1).t.z();
  return r;
}

TEST(KinematicLane, SeparatesTheOdometryTiltFromTheMapTiltAndHoldsTheElevation) {
  const Result with = run(true), without = run(false);
  EXPECT_TRUE(with.stats.tilt_applied);
  EXPECT_NEAR(with.stats.tilt_rad.x(), kTilt.x(), 0.01 * kDeg);
  EXPECT_NEAR(with.stats.tilt_rad.y(), kTilt.y(), 0.01 * kDeg);
  EXPECT_NEAR(with.stats.map_tilt_rad.x(), kMapTilt.x(), 0.01 * kDeg);
  EXPECT_NEAR(with.stats.map_tilt_rad.y(), kMapTilt.y(), 0.01 * kDeg);
  // Uncorrected, the chain climbs 0.2 deg x 160 m = 0.56 m, and the lane follows it.
  EXPECT_GT(without.max_abs_z, 0.4);
  EXPECT_LT(with.max_abs_z, 0.05);
  EXPECT_EQ(with.stats.slips, 0u);
}

TEST(KinematicLane, ALoopClosureRelevelsTheChain) {
  // Without the tilt estimate the chain has climbed 0.2 deg x 80 m = 0.28 m when the robot is back at the
  // start; the loop says it is at the same height, so the priors from there on drop by that much, and those
  // on the way back by their share of it (measured: max |z| up to the loop 0.004 m; 0.24 m with those left alone).
  const Result plain = run(false), looped = run(false, 80);
  EXPECT_EQ(looped.stats.loop_corrections, 1u);
  EXPECT_NEAR(looped.stats.loop_height_removed, 80.0 * std::tan(kTilt.y()), 0.05);
  EXPECT_LT(std::abs(looped.end_z), std::abs(plain.end_z) - 0.2);
  std::cout << "max |z| up to the loop: " << looped.max_abs_z_to_loop << " m\n";
  EXPECT_LT(looped.max_abs_z_to_loop, 0.05);
}

TEST(KinematicLane, RevisitsAtEveryKeyframeDoNotDragTheEarlierLaps) {
  // Five laps, every keyframe after the first loop registered to the one a lap before (5 mm high, 1 cm of
  // noise each): each correction re-levels the chain since the previous one, so the first lap stays where
  // the loop put it and the laps climb only by the registrations' bias (4 laps x 5 mm). Re-levelling back to
  // the old keyframe at each revisit dragged every earlier prior again by each later misclosure: measured
  // max |z| up to the loop 0.185 m, over the run 1.12 m (two simulated factory laps: 3.8 m max abs dz); with
  // the fix 0.0003 and 0.039 m.
  const Result once = run(false, 80, {}, 400.0);
  const Result every = run(false, 80, {true, 0.005, 0.01}, 400.0);
  EXPECT_EQ(every.stats.loop_corrections, 321u);
  std::cout << "max |z| up to the loop: once " << once.max_abs_z_to_loop << " m, every keyframe "
            << every.max_abs_z_to_loop << " m; over the run: once " << once.max_abs_z << ", every keyframe "
            << every.max_abs_z << ", kinematic lane " << every.max_abs_y << " m\n";
  EXPECT_LT(every.max_abs_z_to_loop, once.max_abs_z_to_loop + 0.02);
  EXPECT_LT(every.max_abs_z, 0.08);
  EXPECT_LT(every.max_abs_y, 0.08);
}

TEST(KinematicLane, WarnsWhenALongWalkLeftTheTiltUndetermined) {
  // Around the square the robot turns every 20 m: the fit is determined and there is nothing to warn about;
  // the lane counts the 160 m walked (turning in place adds none).
  KinematicConfig kc;
  const Result square = run(true);
  EXPECT_NEAR(square.stats.path_m, 160.0, 0.5);
  EXPECT_TRUE(square.stats.tilt_determined);
  EXPECT_EQ(untiltedElevationWarning(square.stats, kc), "");
  // 15 m along the first side: undetermined, but too short for a tilt to matter.
  const Result side = run(true, -1, {}, 15.0);
  EXPECT_FALSE(side.stats.tilt_determined);
  EXPECT_EQ(untiltedElevationWarning(side.stats, kc), "");
  // 120 m without a turn (a straight corridor): 0.2 deg would climb 120 m x tan(0.2 deg) = 0.42 m.
  KinematicLaneStats straight = side.stats;
  straight.path_m = 120.0;
  const std::string w = untiltedElevationWarning(straight, kc);
  EXPECT_NE(w.find("never determined over the 120 m walked"), std::string::npos) << w;
  EXPECT_NE(w.find("0.42 m"), std::string::npos) << w;
  EXPECT_NE(w.find("kinematic.tilt_max_sigma_deg"), std::string::npos) << w;
  kc.tilt.estimate = false;  // the user says the odometry is level
  EXPECT_EQ(untiltedElevationWarning(straight, kc), "");
  kc.tilt.estimate = true;
  kc.mode = FusionMode::kOff;  // the lane holds no elevation
  EXPECT_EQ(untiltedElevationWarning(straight, kc), "");
}

/// Ten 1 m keyframe steps along x on flat ground, the controller exact. At keyframe 5 either the LiDAR step is
/// 6 cm too low (its registration jumped) while the chain and the IMU agree, or the chain sinks 6 cm over the
/// step (too slowly for the IMU's step fit: it shows only in the step's height change against the IMU) while
/// the LiDAR step is right. The LiDAR check sees the same 6 cm disagreement in both.
KinematicLaneStats slipCheckAt5(bool chain_sinks, double imu_confirm) {
  KinematicConfig kc;
  kc.tilt.estimate = false;
  kc.slips.imu_confirm = imu_confirm;
  KinematicLane lane(kc);
  Smoother smoother{SmootherConfig{}};
  for (int i = 0; i <= 220; ++i) {  // 20 Hz
    const double t = i / 20.0;
    LegOdometry odo;
    odo.t = t;
    odo.pose = Pose3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(t, 0, chain_sinks && t >= 5.0 ? -0.06 : 0.0));
    lane.addOdometry(odo);
  }
  const Vector6d sigmas = (Vector6d() << 0.002, 0.002, 0.002, 0.02, 0.02, 0.02).finished();
  for (int k = 0; k <= 10; ++k) {
    const Pose3 x(Eigen::Quaterniond::Identity(), Eigen::Vector3d(k, 0, 0));
    smoother.addKeyframe(k, x, Eigen::Vector3d::Zero(), ImuBias());
    if (k == 0) smoother.addPosePrior(0, x, Vector6d::Constant(1e-4));
    else smoother.addLidarOdometry(k - 1, k, Pose3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 0, 0)), sigmas);
    std::optional<Eigen::Vector3d> lidar_step;
    std::optional<ChainJump> imu;
    if (k > 0) {
      lidar_step = Eigen::Vector3d(1, 0, !chain_sinks && k == 5 ? -0.06 : 0.0);
      imu = ChainJump{0.002, k - 0.5, chain_sinks && k == 5 ? -0.06 : 0.0};  // no sharp jump either way
    }
    lane.addKeyframe(smoother, k, k, /*registered=*/true, lidar_step, /*pulled=*/false, imu);
    smoother.optimizeWindow();
  }
  return lane.stats();
}

TEST(KinematicLane, TheImuTellsAChainThatSankFromALidarStepThatJumped) {
  const double confirm = 0.25;  // a gait controller's odometry's default (io::useSourceElevationDefaults)
  const KinematicLaneStats lidar_jumped = slipCheckAt5(false, confirm), chain_sank = slipCheckAt5(true, confirm);
  EXPECT_EQ(lidar_jumped.slips, 0u);  // the chain stays as it is: the LiDAR step was wrong
  EXPECT_EQ(lidar_jumped.slip_height_removed, 0.0);
  EXPECT_EQ(chain_sank.slips, 1u);
  EXPECT_NEAR(chain_sank.slip_height_removed, 0.06, 1e-6);
  EXPECT_EQ(chain_sank.imu_slips, 0u);
  // Without the IMU's say (imu_confirm 0) the LiDAR check takes both for slips.
  const KinematicLaneStats alone = slipCheckAt5(false, 0.0);
  EXPECT_EQ(alone.slips, 1u);
  EXPECT_NEAR(alone.slip_height_removed, 0.06, 1e-6);
}

TEST(OdometryTiltEstimator, OneHeadingCannotTellTheOdometryFromTheMap) {
  OdometryTiltEstimator est;
  const Eigen::Vector2d e(0.003, 0.002), w(0.001, -0.002);
  auto add = [&](double yaw) {  // the map tilt seen in the body frame: Rz(yaw)^T w
    const Eigen::Vector2d seen(std::cos(yaw) * w.x() + std::sin(yaw) * w.y(),
                               -std::sin(yaw) * w.x() + std::cos(yaw) * w.y());
    return est.add(e - seen, Eigen::Vector2d::Zero(), yaw, 1.0);
  };
  for (int i = 0; i < 200; ++i) add(0.3);
  EXPECT_FALSE(est.determined());
  // Once it turns, it can.
  for (int i = 0; i < 200; ++i) add(0.3 + i * 0.05);
  EXPECT_TRUE(est.determined());
  EXPECT_NEAR(est.tilt().x(), 0.003, 1e-4);
  EXPECT_NEAR(est.tilt().y(), 0.002, 1e-4);
  EXPECT_NEAR(est.mapTilt().x(), 0.001, 1e-4);
  EXPECT_NEAR(est.mapTilt().y(), -0.002, 1e-4);
  // A transient far from the fit is refused.
  EXPECT_FALSE(est.add(Eigen::Vector2d(0.2, 0.0), Eigen::Vector2d::Zero(), 0.0, 1.0));
  EXPECT_EQ(est.outliers(), 1u);
}

}  // namespace
}  // namespace legslam

